"""The training loss (KG-Planner Sec. IV-C) and the validation figures, on a device.

The paper's loss over a batch of whole motions,

    l = 1/N_p * sum_p sum_t || theta_{p,t+1} - theta_hat_{p,t+1} ||^2,

plus, when asked, a weighted clearance penalty on every prediction (:mod:`kgp.learning.clearance`), either
the penalty itself or only what a prediction adds over its own target's (``relative``).
"""

from __future__ import annotations

import math

import numpy as np
import torch

from kgp.learning.clearance import human_penetration, self_penetration
from kgp.learning.graph import CORNERS, FEATURES, JOINTS, node_mask
from kgp.model import KGNet
from kgp.model.near import near_features
from kgp.train.motions import MotionSet
from kgp.train.penalty import ObstaclePenalty


class MotionTensors:
    """A MotionSet on a device, with each workspace's node mask precomputed."""

    def __init__(self, data: MotionSet, model: KGNet, device: torch.device) -> None:
        f32 = torch.float32
        self.model = model
        self.robot = model.config.robot  # the clearance spheres are this robot's (kgp.learning.clearance.sphere_model)
        self.current = torch.as_tensor(data.current, dtype=f32, device=device)
        self.target = torch.as_tensor(data.target, dtype=f32, device=device)
        self.goal = torch.as_tensor(data.goal, dtype=f32, device=device)
        self.workspace = torch.as_tensor(data.workspace, dtype=torch.long, device=device)
        self.human = None if data.human is None else torch.as_tensor(data.human, dtype=f32, device=device)
        humans = 0 if data.human is None else data.human.shape[1]
        mask = torch.as_tensor(data.box_mask)
        self.corners = torch.as_tensor(data.corners, dtype=f32, device=device)
        self.box_mask = mask.to(device)
        self.nodes = node_mask(mask, humans).to(device)
        self.offsets = data.offsets
        self.human_radii = torch.as_tensor(data.human_radii, dtype=f32, device=device)
        self.boxes = tuple(torch.as_tensor(a, dtype=torch.bool if a.dtype == bool else f32, device=device) for a in data.boxes)
        self._target_penalty: dict[float, torch.Tensor] = {}
        self._near: tuple[torch.Tensor, torch.Tensor] | None = None  # a rich-near network's channels, per sample
        self.obstacle_penalty = ObstaclePenalty(self.boxes, self.robot)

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
        if self.model.near:
            own = self._with_near(own, idx, current, goal, noise)
        return self.model.propagate_grouped(own, shared, self.nodes[ws][:, 2 * JOINTS :], group, current, goal), idx

    def _with_near(self, own: torch.Tensor, idx: torch.Tensor, current: torch.Tensor, goal: torch.Tensor,
                   noise: float) -> torch.Tensor:
        """``own`` with a ``rich-near`` network's near channels: the samples' own, computed once for every sample
        (they depend on the data alone), or afresh where ``noise`` moved the states."""
        start = FEATURES["rich"]
        if noise > 0:
            at = self.workspace[idx]
            return self.model.with_near(own, current, goal, self.corners[at], self.box_mask[at], self.boxes[0][at])
        if self._near is None:
            self._near = self._all_near()
        own = own.clone()
        own[:, :JOINTS, start:] = self._near[0][idx]
        own[:, JOINTS : 2 * JOINTS, start:] = self._near[1][idx]
        return own

    @torch.no_grad()
    def _all_near(self, chunk: int = 2048) -> tuple[torch.Tensor, torch.Tensor]:
        """Every sample's near channels at its current state and at its goal, (S, 6, 5) each (the goal's once per
        motion: its samples share it)."""
        def channels(q: torch.Tensor, at: torch.Tensor) -> torch.Tensor:
            parts = [near_features(q[i : i + chunk], self.corners[at[i : i + chunk]], self.box_mask[at[i : i + chunk]],
                                   self.boxes[0][at[i : i + chunk]], robot=self.robot) for i in range(0, len(q), chunk)]
            return torch.cat(parts) if parts else q.new_zeros(0, JOINTS, FEATURES["rich-near"] - FEATURES["rich"])

        firsts = torch.as_tensor(self.offsets[:-1], dtype=torch.long, device=self.current.device)
        lengths = torch.as_tensor(np.diff(self.offsets), dtype=torch.long, device=self.current.device)
        goals = channels(self.goal[firsts], self.workspace[firsts]).repeat_interleave(lengths, dim=0)
        return channels(self.current, self.workspace), goals

    def squared_error(self, motions: np.ndarray, noise: float = 0.0, clearance: float = 0.0,
                      margin: float = 0.02, self_clearance: float = 0.0, relative: bool = False) -> torch.Tensor:
        """Per-sample squared error ||theta - theta_hat||^2 of the given motions' samples, (S,),
        plus ``clearance`` times each prediction's clearance penalty (:meth:`penalty`; with
        ``relative``, :meth:`excess_penalty`)."""
        pred, idx = self.forward(motions, noise)
        error = ((pred - self.target[idx]) ** 2).sum(dim=1)
        if clearance > 0:
            value = self.excess_penalty(pred, idx, margin) if relative else self.penalty(pred, idx, margin)
            error = error + clearance * value
        if self_clearance > 0:
            error = error + self_clearance * self_penetration(pred, robot=self.robot)
        return error

    def penalty(self, pred: torch.Tensor, idx: torch.Tensor, margin: float) -> torch.Tensor:
        """The clearance penalty [m^2] (:func:`kgp.learning.clearance.penetration`, evaluated sparsely by
        :class:`kgp.train.penalty.ObstaclePenalty`) of predictions (S, 6) of samples ``idx``, (S,)."""
        value = self.obstacle_penalty(pred, self.workspace[idx], margin)
        if self.human is not None:
            base = self.boxes[0][self.workspace[idx]]
            value = value + human_penetration(pred, base, self.human[idx], self.human_radii[self.workspace[idx]], margin,
                                              robot=self.robot)
        return value

    def target_penalty(self, margin: float, chunk: int = 4096) -> torch.Tensor:
        """:meth:`penalty` of every sample's target, (S,), computed once per margin."""
        if margin not in self._target_penalty:
            with torch.no_grad():
                parts = [self.penalty(self.target[i : i + chunk], torch.arange(i, min(i + chunk, len(self.target)),
                                                                                device=self.target.device), margin)
                         for i in range(0, len(self.target), chunk)]
            self._target_penalty[margin] = torch.cat(parts) if parts else self.target.new_zeros(0)
        return self._target_penalty[margin]

    def excess_penalty(self, pred: torch.Tensor, idx: torch.Tensor, margin: float) -> torch.Tensor:
        """What each prediction's penalty adds over its target's, ``relu(penalty(pred) - penalty(target))`` [m^2], (S,):
        a prediction as near a board as the label it imitates costs nothing, one nearer costs the difference."""
        return (self.penalty(pred, idx, margin) - self.target_penalty(margin)[idx]).clamp(min=0.0)


def evaluate(tensors: MotionTensors, motions: np.ndarray, chunk: int = 256,
             margin: float = 0.02, relative: bool = False) -> tuple[float, float, float]:
    """(paper loss averaged over ``motions``, mean per-step error norm [rad],
    clearance penalty [m^2] with ``margin`` summed over a motion's predictions, averaged over ``motions``;
    with ``relative`` the penalty over the targets', as trained)."""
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
            value = tensors.excess_penalty(pred, idx, margin) if relative else tensors.penalty(pred, idx, margin)
            clear += float(value.sum())
    tensors.model.train(was_training)
    return total / len(motions), norm_sum / max(count, 1), clear / len(motions)
