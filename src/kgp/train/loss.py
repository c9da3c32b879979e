"""The training loss (KG-Planner Sec. IV-C) and the validation figures, on a device.

The paper's loss over a batch of whole motions,

    l = 1/N_p * sum_p sum_t || theta_{p,t+1} - theta_hat_{p,t+1} ||^2,

plus, when asked, a weighted clearance penalty on every prediction (:mod:`kgp.clearance`).
"""

from __future__ import annotations

import math

import numpy as np
import torch

from kgp.clearance import human_penetration, penetration, self_penetration
from kgp.graph import CORNERS, JOINTS, node_mask
from kgp.model import KGNet
from kgp.train.motions import MotionSet


class MotionTensors:
    """A MotionSet on a device, with each workspace's node mask precomputed."""

    def __init__(self, data: MotionSet, model: KGNet, device: torch.device) -> None:
        f32 = torch.float32
        self.model = model
        self.robot = model.config.robot  # the clearance spheres are this robot's (kgp.clearance.sphere_model)
        self.current = torch.as_tensor(data.current, dtype=f32, device=device)
        self.target = torch.as_tensor(data.target, dtype=f32, device=device)
        self.goal = torch.as_tensor(data.goal, dtype=f32, device=device)
        self.workspace = torch.as_tensor(data.workspace, dtype=torch.long, device=device)
        self.human = None if data.human is None else torch.as_tensor(data.human, dtype=f32, device=device)
        humans = 0 if data.human is None else data.human.shape[1]
        mask = torch.as_tensor(data.box_mask)
        self.corners = torch.as_tensor(data.corners, dtype=f32, device=device)
        self.nodes = node_mask(mask, humans).to(device)
        self.offsets = data.offsets
        self.human_radii = torch.as_tensor(data.human_radii, dtype=f32, device=device)
        self.boxes = tuple(torch.as_tensor(a, dtype=torch.bool if a.dtype == bool else f32, device=device) for a in data.boxes)

    def forward(self, motions: np.ndarray, noise: float = 0.0) -> tuple[torch.Tensor, torch.Tensor]:
        """(predicted next states (S, 6), sample indices (S,)) for the given motions' samples.

        Obstacle / human node embeddings are computed once per motion (they do not
        depend on the joints), see :meth:`KGNet.propagate_grouped`. ``noise`` [rad]:
        Gaussian noise on the input states (torch's seeded generator).
        """
        device = self.current.device
        starts, ends = self.offsets[motions], self.offsets[motions + 1]
        idx = torch.as_tensor(np.concatenate([np.arange(a, b) for a, b in zip(starts, ends)]), dtype=torch.long, device=device)
        group = torch.as_tensor(np.repeat(np.arange(len(motions)), ends - starts), dtype=torch.long, device=device)
        first = torch.as_tensor(starts, dtype=torch.long, device=device)
        ws = self.workspace[first]
        human = None if self.human is None else self.human[first]
        zeros = self.current.new_zeros(len(motions), 6)
        shared = self.model.features(zeros, zeros, self.corners[ws], human)[:, 2 * JOINTS :]
        current, goal = self.current[idx], self.goal[idx]
        if noise > 0:
            current = current + noise * torch.randn(current.shape, dtype=current.dtype).to(device)
        own = self.model.features(current, goal, self.corners.new_zeros(len(idx), 0, CORNERS, 3))
        return self.model.propagate_grouped(own, shared, self.nodes[ws][:, 2 * JOINTS :], group, current, goal), idx

    def squared_error(self, motions: np.ndarray, noise: float = 0.0, clearance: float = 0.0,
                      margin: float = 0.02, self_clearance: float = 0.0) -> torch.Tensor:
        """Per-sample squared error ||theta - theta_hat||^2 of the given motions' samples, (S,),
        plus ``clearance`` times each prediction's clearance penalty (:meth:`penalty`)."""
        pred, idx = self.forward(motions, noise)
        error = ((pred - self.target[idx]) ** 2).sum(dim=1)
        if clearance > 0:
            error = error + clearance * self.penalty(pred, idx, margin)
        if self_clearance > 0:
            error = error + self_clearance * self_penetration(pred, robot=self.robot)
        return error

    def penalty(self, pred: torch.Tensor, idx: torch.Tensor, margin: float) -> torch.Tensor:
        """The clearance penalty [m^2] (:func:`kgp.clearance.penetration`) of predictions (S, 6) of samples ``idx``, (S,)."""
        base, centre, rotation, half, mask, kind = (a[self.workspace[idx]] for a in self.boxes)
        value = penetration(pred, base, centre, rotation, half, mask, margin, kind=kind, robot=self.robot)
        if self.human is not None:
            value = value + human_penetration(pred, base, self.human[idx], self.human_radii[self.workspace[idx]], margin,
                                              robot=self.robot)
        return value


def evaluate(tensors: MotionTensors, motions: np.ndarray, chunk: int = 256,
             margin: float = 0.02) -> tuple[float, float, float]:
    """(paper loss averaged over ``motions``, mean per-step error norm [rad],
    clearance penalty [m^2] with ``margin`` summed over a motion's predictions, averaged over ``motions``)."""
    if len(motions) == 0:
        return math.nan, math.nan, math.nan
    was_training = tensors.model.training
    tensors.model.eval()
    total, norm_sum, count, clear = 0.0, 0.0, 0, 0.0
    with torch.no_grad():
        for i in range(0, len(motions), chunk):
            pred, idx = tensors.forward(motions[i : i + chunk])
            err = ((pred - tensors.target[idx]) ** 2).sum(dim=1)
            total += float(err.sum())
            norm_sum += float(err.sqrt().sum())
            count += len(err)
            clear += float(tensors.penalty(pred, idx, margin).sum())
    tensors.model.train(was_training)
    return total / len(motions), norm_sum / max(count, 1), clear / len(motions)
