"""What :meth:`kgp.model.KGNet.predict` keeps between a planner's calls: the shared nodes of the
last workspace seen and what every layer computes from them alone.

A planner asks for one or two predictions per step, always in the same workspace; the obstacle
and human nodes (and their part of each layer) do not depend on the joints, so they are computed
once per workspace and set of weights, not once per call. The fast path (:mod:`kgp.model.inference`)
keeps its own numpy plan of the same quantities, computed without torch.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from kgp.learning.graph import JOINTS, node_mask
from kgp.model import inference
from kgp.model.layers import normalisation


class SharedNodes:
    """The cache of one network (inference only): the shared nodes' features and their per-layer sums.

    Its methods take the network (a :class:`kgp.model.KGNet`) as an argument: the network holds
    the cache, so this module cannot import it.
    """

    def __init__(self) -> None:
        self._nodes: tuple[bytes, torch.Tensor, torch.Tensor] | None = None
        self._serial = 0  # bumped whenever the nodes change
        self._plan: dict[str, Any] | None = None
        self._weights: inference.Weights | None = None  # the fast path's copy of the weights
        self._fast_plan: inference.Plan | None = None  # the fast path's copy of the plan

    def nodes(self, model: torch.nn.Module, corners, box_mask, human, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Obstacle / human node features and mask, (G, M, F) and (G, M), cached for the last
        workspace seen; G = 1 when the whole batch shares one workspace. In the dtype and on the
        device of the network's weights (float32 on the CPU but for a converted network)."""
        like = model.output.weight
        key, corners, human_np, mask_np = _workspace_key(corners, box_mask, human, batch, like)
        if self._nodes is not None and self._nodes[0] == key:
            return self._nodes[1], self._nodes[2]
        per_graph = corners.ndim == 4 or (human_np is not None and human_np.ndim == 3) or mask_np is not None and mask_np.ndim == 2
        groups = batch if per_graph else 1
        corners_t = torch.from_numpy(corners)
        corners_t = corners_t.expand(groups, -1, -1, -1) if corners_t.dim() == 4 else corners_t.unsqueeze(0).expand(groups, -1, -1, -1)
        human_t = None
        if human_np is not None:
            human_t = torch.from_numpy(human_np)
            human_t = human_t.expand(groups, -1, -1) if human_t.dim() == 3 else human_t.unsqueeze(0).expand(groups, -1, -1)
        if mask_np is None:
            mask_t = torch.ones(corners_t.shape[:2], dtype=torch.bool)
        else:
            mask_t = torch.from_numpy(mask_np)
            mask_t = mask_t.expand(groups, -1) if mask_t.dim() == 2 else mask_t.unsqueeze(0).expand(groups, -1)
        zeros = corners_t.new_zeros(groups, JOINTS)
        own = 2 * JOINTS
        shared = model.features(zeros, zeros, corners_t, human_t)[:, own:].contiguous()
        humans = 0 if human_t is None else human_t.shape[1]
        self._nodes = (key, shared.to(like), node_mask(mask_t, humans)[:, own:].contiguous().to(like.device))
        self._serial += 1
        return self._nodes[1], self._nodes[2]

    def plan(self, model: torch.nn.Module, shared: torch.Tensor, shared_mask: torch.Tensor, batch: int,
             version: tuple | None = None) -> dict[str, Any]:
        """What :meth:`KGNet.propagate_grouped` computes from the shared nodes alone, per layer,
        cached until the workspace or the weights change.

        ``version``: the weights' version key (``KGNet.weights_version()``); default: read here.
        """
        if version is None:
            version = model.weights_version()
        key = (self._serial, batch, version)
        if self._plan is not None and self._plan["key"] == key:
            return self._plan
        with torch.no_grad():  # the fast path calls this outside predict's inference mode
            self._plan = self._build_plan(model, shared, shared_mask, batch, key)
        return self._plan

    def fast(self, model: torch.nn.Module, corners, box_mask, human, batch: int, version: tuple) -> tuple[inference.Weights, inference.Plan]:
        """The fast path's weights and plan (:mod:`kgp.model.inference`, no torch): the weights read
        from the module again only when their ``version`` changes, the plan computed again only for
        another workspace, arm, batch size or weights (arguments as :meth:`nodes`)."""
        if self._weights is None or self._weights.key != version:
            self._weights = inference.read_weights(model, version)
        key = (_workspace_key(corners, box_mask, human, batch, None)[0], version)
        if self._fast_plan is None or self._fast_plan.key != key:
            self._fast_plan = inference.shared_plan(self._weights, corners, box_mask, human, batch, key)
        return self._weights, self._fast_plan

    @staticmethod
    def _build_plan(model: torch.nn.Module, shared: torch.Tensor, shared_mask: torch.Tensor, batch: int, key: tuple) -> dict[str, Any]:
        groups = shared.shape[0]
        group = torch.zeros(batch, dtype=torch.long) if groups == 1 else torch.arange(batch)
        group = group.to(shared.device)
        present = shared_mask.to(shared.dtype).unsqueeze(-1)
        chain, inv_sqrt, own_scale = normalisation(model.config.spec.degree, present, group)
        sums, g = [], shared
        for conv in model.convs:
            gw = g @ conv.weight.T
            sums.append((present * gw).sum(dim=1, keepdim=True)[group])
            g = torch.relu(own_scale * gw + conv.bias)
        return {
            "key": key, "chain": chain, "inv_sqrt": inv_sqrt, "own_scale": own_scale, "sums": sums,
            "readout": (present * g).sum(dim=1)[group],
        }


def _workspace_key(corners, box_mask, human, batch: int, like: torch.Tensor | None) -> tuple[bytes, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(the cache key of a workspace, its corners, arm and mask as arrays in the dtype of ``like``:
    float64 for a float64 network, else float32)."""
    dtype = np.float64 if like is not None and like.dtype == torch.float64 else np.float32
    corners = np.asarray(corners, dtype=dtype)
    human = None if human is None else np.asarray(human, dtype=dtype)
    mask = None if box_mask is None else np.asarray(box_mask, dtype=bool)
    key = b"|".join(
        [corners.tobytes(), str(corners.shape).encode(), b"" if mask is None else mask.tobytes() + str(mask.shape).encode(),
         b"" if human is None else human.tobytes() + str(human.shape).encode(), str(batch).encode(),
         b"" if like is None else str((like.dtype, like.device)).encode()]
    )
    return key, corners, human, mask
