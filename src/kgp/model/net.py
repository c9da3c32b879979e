"""The motion generator :class:`KGNet` (KG-Planner Sec. IV-B): stacked graph convolutions, a sum
read-out over all nodes and an output layer to the next configuration."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

from kgp.errors import InputError
from kgp.learning.graph import FEATURES, JOINTS, Graph, node_features
from kgp.model import inference
from kgp.model.config import ModelConfig
from kgp.model.layers import GraphConvolution, normalisation, straight_step
from kgp.model.memory import SharedNodes
from kgp.model.near import near_features, near_kernel, planning_arrays


class KGNet(nn.Module):
    r"""KG-Planner's motion generator Delta_gen.

    .. math::
        H^k = \mathrm{ReLU}(\hat A H^{k-1} W^{k-1}),\quad
        \hat\theta = O_w\Big(\sum_{v_m \in G} h^K_{v_m}\Big)

    For a ``residual`` arch the output is ``q + step * O_w(...)`` (plus the straight
    step toward the goal for ``straight_prior``); see :data:`ARCHS`.

    :meth:`forward` is the literal dense product; :meth:`propagate_grouped` (training)
    and :meth:`predict` (planning) compute the same without N x N matrices; ``predict``
    without torch for float32 networks on the CPU (:mod:`kgp.model.inference`), with
    :meth:`predict_torch` as its reference.

    Args:
        config: the :class:`ModelConfig`.

    Shapes:
        - input: a :class:`kgp.learning.graph.Graph` (features (B, N, F), adjacency (B, N, N),
          mask (B, N)), the current configurations (B, 6) [rad] and the goals (B, 6)
        - output: next configurations (B, 6) [rad]
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        if config.robot is None:
            raise InputError("a network is for one robot: ModelConfig.robot must name it (a training run takes its dataset's)")
        self.config = config
        width = FEATURES[config.spec.features]
        sizes = [width] + [config.hidden] * config.layers
        self.convs = nn.ModuleList(GraphConvolution(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        readout = config.hidden * (1 + JOINTS if config.spec.joint_readout else 1)
        self.output = nn.Linear(readout, 6)
        self._shared = SharedNodes()  # predict's cache (a plain object: not in the state dict)
        self._near_arrays: tuple | None = None  # a rich-near network's workspace arrays (kgp.model.near)
        #: ``predict`` runs :mod:`kgp.model.inference` (numba, no torch) where it covers the network; False: torch.
        #: Default True unless ``KGP_TORCH_INFERENCE=1`` was set when the network was built.
        self.fast_inference = not inference.torch_inference_forced()
        self._parameters_seen: tuple[torch.Tensor, ...] | None = None
        self._generation = 0  # bumped when .to() / .double() / ... replace the parameters' storage
        self._coverage: tuple[int, bool] | None = None  # (generation, inference.supported)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for conv in self.convs:
            conv.reset_parameters()
        self.output.reset_parameters()

    def _apply(self, fn, recurse: bool = True):
        # .to(), .double(), .cuda() give the parameters new storage: the fast path must read them again
        out = super()._apply(fn, recurse)
        self._parameters_seen, self._generation = None, self._generation + 1
        return out

    def __setstate__(self, state) -> None:
        # a copy (deepcopy, pickle) starts its parameters' version counters afresh: cached work keyed
        # on the original's counters could match the copy's after as many updates
        super().__setstate__(state)
        self._shared, self._parameters_seen, self._coverage = SharedNodes(), None, None
        self._near_arrays = None

    def weights_version(self) -> tuple:
        """A key that changes whenever the weights may have: every parameter's version counter
        (bumped by in-place updates: optimizer steps, ``load_state_dict``) and a generation bumped
        by ``.to()`` / ``.double()`` / ``.cuda()``. Costs about 2 microseconds (no module traversal).
        A parameter replaced by assignment (``conv.weight = nn.Parameter(...)``) is not seen: update
        weights in place."""
        if self._parameters_seen is None:
            self._parameters_seen = tuple(self.parameters())
        return (self._generation, *(p._version for p in self._parameters_seen))

    def _covered(self) -> bool:
        """:func:`kgp.model.inference.supported`, asked again only after ``.to()`` and the like
        (dtype and device change only there)."""
        if self._coverage is None or self._coverage[0] != self._generation:
            self._coverage = (self._generation, inference.supported(self))
        return self._coverage[1]

    @property
    def human_nodes(self) -> int:
        """Human-arm joint nodes the model was trained with (0: a static model)."""
        return self.config.human_nodes

    def forward(self, graph: Graph, current: torch.Tensor, goal: torch.Tensor | None = None) -> torch.Tensor:
        """The literal computation: dense ``A_hat @ (H W)`` with the graph's adjacency.

        The reference the two fast paths are tested against (tests/test_graph.py, tests/test_model.py);
        training runs :meth:`propagate_grouped`, planning :meth:`predict`.
        """
        h = graph.features
        for conv in self.convs:
            h = conv(h, graph.adjacency)
        readout = (h * graph.mask.unsqueeze(-1).to(h.dtype)).sum(dim=1)
        return self._head(readout, h, current, goal)

    def propagate_grouped(
        self, own: torch.Tensor, shared: torch.Tensor, shared_mask: torch.Tensor, group: torch.Tensor, current: torch.Tensor,
        goal: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """The paper's propagation with the obstacle / human nodes computed once per group.

        Equal to :meth:`forward` up to rounding (tested). With the directional
        adjacency every goal / obstacle / human node has degree 1, so its row of
        ``A_hat`` is its self-loop: its embedding never depends on the joints, and
        graphs that share a workspace (all steps of a motion, or the forward and
        backward query of the planner) share those embeddings. Joint row ``i`` is
        the chain part plus ``1 / sqrt(d_i)`` times the sum over the present
        non-joint nodes, ``d_i = 1 + chain neighbours + present non-joint nodes``.

        Shapes:
            - own: current-joint and goal node features (B, 12, F)
            - shared: obstacle / human node features (G, M, F); shared_mask (G, M) bool
            - group: which shared set each graph uses, (B,) long in [0, G)
            - current: (B, 6) [rad] -> output (B, 6) [rad]
            - goal: (B, 6) [rad], needed by a ``straight_prior`` arch only
        """
        present = shared_mask.to(own.dtype).unsqueeze(-1)  # (G, M, 1)
        chain, inv_sqrt, own_scale = normalisation(self.config.spec.degree, present, group)
        h, g = own, shared
        for conv in self.convs:
            xw = h @ conv.weight.T
            gw = g @ conv.weight.T
            incoming = xw[:, JOINTS:].sum(dim=1, keepdim=True) + (present * gw).sum(dim=1, keepdim=True)[group]
            joints = torch.bmm(chain, xw[:, :JOINTS]) + inv_sqrt * incoming
            h = torch.relu(torch.cat([joints, own_scale * xw[:, JOINTS:]], dim=1) + conv.bias)
            g = torch.relu(own_scale * gw + conv.bias)
        readout = h.sum(dim=1) + (present * g).sum(dim=1)[group]
        return self._head(readout, h, current, goal)

    def _head(self, readout: torch.Tensor, h: torch.Tensor, current: torch.Tensor, goal: torch.Tensor | None) -> torch.Tensor:
        """Output layer O_w on the read-out (B, hidden); ``h`` (B, >=6, hidden) holds the joint nodes first."""
        spec = self.config.spec
        if spec.joint_readout:
            readout = torch.cat([readout, h[:, :JOINTS].flatten(1)], dim=1)
        out = self.output(readout)
        if not spec.residual:
            return out
        out = current + self.config.step * out
        if spec.straight_prior:
            if goal is None:
                raise ValueError(f"arch {self.config.arch!r} needs the goal configurations")
            out = out + straight_step(current, goal, self.config.step)
        return out

    def features(self, current: torch.Tensor, goal: torch.Tensor, corners: torch.Tensor, human: torch.Tensor | None = None) -> torch.Tensor:
        """This arch's node features, (B, N, F)."""
        return node_features(current, goal, corners, human, self.config.spec.features, self.config.stats)

    @property
    def near(self) -> bool:
        """Whether the joint and goal nodes carry :mod:`kgp.model.near`'s channels (a ``rich-near`` arch)."""
        return self.config.spec.features == "rich-near"

    def with_near(self, own: torch.Tensor, current: torch.Tensor, goal: torch.Tensor, corners: torch.Tensor,
                  mask: torch.Tensor, base: torch.Tensor | None = None) -> torch.Tensor:
        """``own`` (B, 12, F) with the near channels of the current and goal nodes filled in for a ``rich-near``
        arch (unchanged otherwise); corners (B, K, 8, 3) [m], mask (B, K) bool, base (B, 3) or None."""
        if not self.near:
            return own
        start = FEATURES["rich"]
        own = own.clone()
        robot = self.config.robot
        own[:, :JOINTS, start:] = near_features(current, corners, mask, base, robot=robot).to(own.dtype)
        own[:, JOINTS : 2 * JOINTS, start:] = near_features(goal, corners, mask, base, robot=robot).to(own.dtype)
        return own

    def predict(self, current, goal, corners, box_mask=None, human=None, base=None) -> np.ndarray:
        """Next configurations for a batch, numpy in and out (the planner's entry).

        Forward and backward branches of the bi-directional planner go in one call:
        ``current = [q_a, q_b]``, ``goal = [q_b, q_a]``. The obstacle / human nodes' part is
        computed once per workspace, arm pose and batch size (:mod:`kgp.model.memory`); where
        :func:`kgp.model.inference.supported` covers the network (float32 on the CPU) and
        :attr:`fast_inference` is on, everything runs without torch (:mod:`kgp.model.inference`:
        one float32 numba kernel per call, 11-15x faster than torch for B = 1 or 2, equal to it
        within 1e-5 rad, tested), else in torch (:meth:`predict_torch`). Any B.

        Args:
            current: (B, 6) or (6,) [rad].
            goal: (B, 6) or (6,) [rad].
            corners: (K, 8, 3) shared by the batch, or (B, K, 8, 3) [m].
            box_mask: (B, K) bool for padded ``corners``; default all present.
            human: (B, H, 3) or (H, 3) [m] or None.
            base: the robot's base (3,) [m] for a ``rich-near`` arch's link positions; None: the origin.

        Returns:
            (B, 6) or (6,) [rad], float64.

        Raises:
            InputError: ``human`` is missing for a model with human nodes, given to
                one without, or has another number of joints than the model's.
        """
        self._check_human(human)
        version = self.weights_version()
        if not (self.fast_inference and self._covered()):
            return self._predict_torch(current, goal, corners, box_mask, human, version, base)
        current = np.asarray(current, dtype=np.float32)
        single = current.ndim == 1
        current = np.atleast_2d(current)
        goal = np.atleast_2d(np.asarray(goal, dtype=np.float32))
        weights, plan = self._shared.fast(self, corners, box_mask, human, current.shape[0], version)
        extra = self._near_channels(current, goal, corners, box_mask, base) if self.near else None
        out = inference.forward(weights, plan, current, goal, extra).astype(np.float64)
        return out[0] if single else out

    def compiled_arrays(self, corners, human=None, batch: int = 2) -> tuple | None:
        """What :func:`kgp.model.inference._forward` takes after the configurations, for compiled code that runs
        :meth:`predict`'s fast path itself (the weights and this workspace's plan for ``batch`` graphs, cached as
        :meth:`predict` caches them); None where :meth:`predict` would run torch. Arguments as :meth:`predict`'s."""
        self._check_human(human)
        if not (self.fast_inference and self._covered()) or self.near:  # compiled callers give no near channels
            return None
        return inference.kernel_arguments(*self._shared.fast(self, corners, None, human, batch, self.weights_version()))

    def predict_torch(self, current, goal, corners, box_mask=None, human=None, base=None) -> np.ndarray:
        """:meth:`predict` through torch, whatever :attr:`fast_inference` says: the reference of the fast path."""
        self._check_human(human)
        return self._predict_torch(current, goal, corners, box_mask, human, self.weights_version(), base)

    @torch.inference_mode()
    def _predict_torch(self, current, goal, corners, box_mask, human, version: tuple, base=None) -> np.ndarray:
        like = self.output.weight  # a network converted with .double() / .to(device) computes there
        dtype = np.float64 if like.dtype == torch.float64 else np.float32
        current = np.asarray(current, dtype=dtype)
        single = current.ndim == 1
        current_t = torch.from_numpy(np.atleast_2d(current)).to(like)
        goal_t = torch.from_numpy(np.atleast_2d(np.asarray(goal, dtype=dtype))).to(like)
        batch = current_t.shape[0]
        shared, shared_mask = self._shared.nodes(self, corners, box_mask, human, batch)
        plan = self._shared.plan(self, shared, shared_mask, batch, version)
        own = self.features(current_t, goal_t, current_t.new_zeros(batch, 0, 8, 3))
        if self.near:
            own = self.with_near(own, current_t, goal_t, *_near_inputs(corners, box_mask, batch, base, current_t))
        out = self._propagate_planned(own, plan, current_t, goal_t).double().cpu().numpy()
        return out[0] if single else out

    def _near_channels(self, current: np.ndarray, goal: np.ndarray, corners, box_mask, base) -> np.ndarray:
        """The own nodes' near channels (B, 12, 5) for the fast path: :func:`kgp.model.near.near_kernel`, its
        workspace arrays kept for the last workspace seen."""
        corners = np.asarray(corners, dtype=np.float64)
        if corners.ndim == 4:  # one workspace per graph: rare (tests); each row apart
            rows = [self._near_channels(current[b : b + 1], goal[b : b + 1], corners[b],
                                        None if box_mask is None else np.asarray(box_mask)[b], base) for b in range(len(current))]
            return np.concatenate(rows)
        key = (corners.tobytes(), None if box_mask is None else np.asarray(box_mask, bool).tobytes(),
               None if base is None else tuple(np.asarray(base, float)))
        if self._near_arrays is None or self._near_arrays[0] != key:
            self._near_arrays = (key, planning_arrays(corners, box_mask, base, self.config.robot))
        both = near_kernel(np.concatenate([current, goal]).astype(np.float64), *self._near_arrays[1])
        return np.concatenate([both[: len(current)], both[len(current):]], axis=1).astype(np.float32)

    def _check_human(self, human) -> None:
        wanted = self.config.human_nodes
        if human is None:
            if wanted:
                raise InputError(
                    f"this model was trained with the worker's arm ({wanted} human nodes); pass human= its joints (H, 3) or (B, H, 3) [m]"
                )
            return
        if not wanted:
            raise InputError("this model was trained without a human (human_nodes 0); call predict without human=")
        shape = np.shape(human)
        if len(shape) not in (2, 3) or shape[-2:] != (wanted, 3):
            raise InputError(f"human must have shape ({wanted}, 3) or (B, {wanted}, 3) [m] for this model, got {shape}")

    def _propagate_planned(self, own: torch.Tensor, plan: dict[str, Any], current: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """:meth:`propagate_grouped` with the shared nodes' part taken from ``plan`` (:meth:`SharedNodes.plan`)."""
        h = own
        for conv, incoming in zip(self.convs, plan["sums"]):
            xw = h @ conv.weight.T
            joints = torch.bmm(plan["chain"], xw[:, :JOINTS]) + plan["inv_sqrt"] * (xw[:, JOINTS:].sum(dim=1, keepdim=True) + incoming)
            h = torch.relu(torch.cat([joints, plan["own_scale"] * xw[:, JOINTS:]], dim=1) + conv.bias)
        return self._head(h.sum(dim=1) + plan["readout"], h, current, goal)


def _near_inputs(corners, box_mask, batch: int, base, like: torch.Tensor) -> tuple:
    """(corners (B, K, 8, 3), mask (B, K), base (3,) or None) as :meth:`KGNet.with_near` takes them, from
    :meth:`KGNet.predict`'s arguments."""
    corners_t = torch.as_tensor(np.asarray(corners), dtype=like.dtype)
    if corners_t.dim() == 3:
        corners_t = corners_t.unsqueeze(0).expand(batch, -1, -1, -1)
    if box_mask is None:
        mask = torch.ones(corners_t.shape[:2], dtype=torch.bool)
    else:
        mask = torch.as_tensor(np.asarray(box_mask), dtype=torch.bool)
        mask = mask.unsqueeze(0).expand(batch, -1) if mask.dim() == 1 else mask
    base_t = None if base is None else torch.as_tensor(np.asarray(base, dtype=float), dtype=like.dtype)
    return corners_t, mask, base_t
