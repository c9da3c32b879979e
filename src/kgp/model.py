"""The motion generator (KG-Planner Sec. IV-B): stacked graph convolutions, a sum
read-out over all nodes and an output layer to the next configuration.

Architectures are named variants in :data:`ARCHS` (picked by name, not by an
if-chain); ``paper`` is the paper's network, the others are measured in
docs/model.md.
"""

from __future__ import annotations

import hashlib
import math
import os
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from kgp._io import atomic_path
from kgp.archs import ARCHS, DEFAULT_ARCH, Arch  # noqa: F401 - Arch, DEFAULT_ARCH re-exported
from kgp.errors import FormatError, InputError
from kgp.formats import CHECKPOINT_REQUIRED, MODEL_FORMAT
from kgp.graph import FEATURES, JOINTS, FeatureStats, Graph, node_features, node_mask, structure

#: The joint chain with self-loops, (6, 6), and each joint's degree within it.
_CHAIN = structure(0)[:JOINTS, :JOINTS] + torch.eye(JOINTS, dtype=torch.float64)
_CHAIN_DEGREE = _CHAIN.sum(dim=1)




@dataclass(frozen=True)
class ModelConfig:
    """Everything needed to rebuild a :class:`KGNet`.

    Attributes:
        arch: a key of :data:`ARCHS`.
        hidden: width of every graph-convolution layer.
        layers: number of graph-convolution layers (K in the paper).
        step: largest joint-space step [rad] between consecutive training targets.
        robot: robot model name.
        obstacle_mean: mean obstacle corner position [m] (feature normalisation).
        obstacle_std: its per-axis standard deviation [m].
        human_nodes: human-arm joint nodes per graph (4 for a model trained with the
            worker's arm, 0 without); :meth:`KGNet.predict` then needs (refuses) ``human``.
    """

    arch: str = DEFAULT_ARCH
    hidden: int = 64
    layers: int = 3
    step: float = 0.3
    robot: str = "ur5e"
    obstacle_mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    obstacle_std: tuple[float, float, float] = (1.0, 1.0, 1.0)
    human_nodes: int = 0

    def __post_init__(self) -> None:
        if self.arch not in ARCHS:
            raise InputError(f"unknown arch {self.arch!r}; allowed: {', '.join(ARCHS)}")
        if self.hidden < 1 or self.layers < 1:
            raise InputError("hidden and layers must be >= 1")
        if not (self.step > 0 and math.isfinite(self.step)):
            raise InputError(f"step must be a positive number of radians, got {self.step}")
        if isinstance(self.human_nodes, bool) or not isinstance(self.human_nodes, int) or self.human_nodes < 0:
            raise InputError(f"human_nodes must be an integer >= 0, got {self.human_nodes!r}")
        object.__setattr__(self, "obstacle_mean", tuple(float(v) for v in self.obstacle_mean))
        object.__setattr__(self, "obstacle_std", tuple(float(v) for v in self.obstacle_std))

    @property
    def stats(self) -> FeatureStats:
        return FeatureStats(self.obstacle_mean, self.obstacle_std)

    @property
    def spec(self) -> Arch:
        return ARCHS[self.arch]

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["obstacle_mean"] = list(self.obstacle_mean)
        out["obstacle_std"] = list(self.obstacle_std)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ModelConfig":
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in data.items() if k in known})


class GraphConvolution(nn.Module):
    r"""Layer-wise propagation rule of Kipf & Welling (2017), the paper's Eq. (2).

    .. math::
        H' = \mathrm{ReLU}\big(\hat A \, H W + b\big), \qquad
        \hat A = \tilde D^{-1/2} (A + I) \tilde D^{-1/2}

    The bias ``b`` is PyTorch Geometric's ``GCNConv`` default; the paper's equation
    omits biases as is customary.

    Args:
        in_channels: input feature width F_in.
        out_channels: output width F_out.

    Shapes:
        - input: features (B, N, F_in), adjacency (B, N, N) with row = receiving node
        - output: (B, N, F_out)
    """

    def __init__(self, in_channels: int, out_channels: int) -> None:
        super().__init__()
        self.in_channels = in_channels
        self.out_channels = out_channels
        self.weight = nn.Parameter(torch.empty(out_channels, in_channels))
        self.bias = nn.Parameter(torch.empty(out_channels))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        nn.init.kaiming_uniform_(self.weight, a=math.sqrt(5))
        bound = 1.0 / math.sqrt(self.in_channels)
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor, adjacency: torch.Tensor) -> torch.Tensor:
        return torch.relu(torch.bmm(adjacency, x @ self.weight.T) + self.bias)

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}"


class KGNet(nn.Module):
    r"""KG-Planner's motion generator Delta_gen.

    .. math::
        H^k = \mathrm{ReLU}(\hat A H^{k-1} W^{k-1}),\quad
        \hat\theta = O_w\Big(\sum_{v_m \in G} h^K_{v_m}\Big)

    For a ``residual`` arch the output is ``q + step * O_w(...)`` (plus the straight
    step toward the goal for ``straight_prior``); see :data:`ARCHS`.

    :meth:`forward` is the literal dense product; :meth:`propagate_grouped` (training)
    and :meth:`predict` (planning) compute the same without N x N matrices.

    Args:
        config: the :class:`ModelConfig`.

    Shapes:
        - input: a :class:`kgp.graph.Graph` (features (B, N, F), adjacency (B, N, N),
          mask (B, N)), the current configurations (B, 6) [rad] and the goals (B, 6)
        - output: next configurations (B, 6) [rad]
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = config
        width = FEATURES[config.spec.features]
        sizes = [width] + [config.hidden] * config.layers
        self.convs = nn.ModuleList(GraphConvolution(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        readout = config.hidden * (1 + JOINTS if config.spec.joint_readout else 1)
        self.output = nn.Linear(readout, 6)
        self._cache: tuple[bytes, torch.Tensor, torch.Tensor] | None = None
        self._shared_serial = 0
        self._plan_cache: dict[str, Any] | None = None
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for conv in self.convs:
            conv.reset_parameters()
        self.output.reset_parameters()

    @property
    def human_nodes(self) -> int:
        """Human-arm joint nodes the model was trained with (0: a static model)."""
        return self.config.human_nodes

    def forward(self, graph: Graph, current: torch.Tensor, goal: torch.Tensor | None = None) -> torch.Tensor:
        """The literal computation: dense ``A_hat @ (H W)`` with the graph's adjacency."""
        h = graph.features
        for conv in self.convs:
            h = conv(h, graph.adjacency)
        readout = (h * graph.mask.unsqueeze(-1).to(h.dtype)).sum(dim=1)
        return self._head(readout, h, current, goal)

    def propagate(self, features: torch.Tensor, mask: torch.Tensor, current: torch.Tensor, goal: torch.Tensor | None = None) -> torch.Tensor:
        """:meth:`forward` for graphs with the module's standard structure, without an N x N product.

        Shapes: features (B, N, F), mask (B, N) bool, current (B, 6) -> (B, 6).
        """
        group = torch.arange(features.shape[0], device=features.device)
        own = 2 * JOINTS
        return self.propagate_grouped(features[:, :own], features[:, own:], mask[:, own:], group, current, goal)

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
        chain, inv_sqrt, own_scale = self._normalisation(present, group)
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

    def _normalisation(self, present: torch.Tensor, group: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, float]:
        """The rows of ``A_hat`` in closed form: (chain part (B, 6, 6), the weight of every
        non-joint node in a joint row (B, 6, 1), a non-joint node's self-loop weight).

        ``receivers``: joint degree 1 + chain neighbours + present non-joint nodes, non-joint
        degree 1. ``senders`` (the paper's D~): joint degree 1 + chain neighbours (a joint
        sends only along the chain), non-joint degree 1 + 6 (it sends to every joint).
        """
        if self.config.spec.degree == "senders":
            degree = _CHAIN_DEGREE.to(present).expand(len(group), JOINTS)
            other = 1.0 + JOINTS
        else:
            degree = _CHAIN_DEGREE.to(present) + (JOINTS + present.sum(dim=1))[group]  # (B, 6)
            other = 1.0
        inv_sqrt = degree.rsqrt()
        chain = _CHAIN.to(present) * (inv_sqrt.unsqueeze(-1) * inv_sqrt.unsqueeze(-2))
        return chain, inv_sqrt.unsqueeze(-1) / math.sqrt(other), 1.0 / other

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

    def embeddings(self, graph: Graph) -> torch.Tensor:
        """Node embeddings after the last layer, (B, N, hidden)."""
        h = graph.features
        for conv in self.convs:
            h = conv(h, graph.adjacency)
        return h

    def features(self, current: torch.Tensor, goal: torch.Tensor, corners: torch.Tensor, human: torch.Tensor | None = None) -> torch.Tensor:
        """This arch's node features, (B, N, F)."""
        return node_features(current, goal, corners, human, self.config.spec.features, self.config.stats)

    @torch.inference_mode()
    def predict(self, current, goal, corners, box_mask=None, human=None) -> np.ndarray:
        """Next configurations for a batch, numpy in and out (the planner's entry).

        Forward and backward branches of the bi-directional planner go in one call:
        ``current = [q_a, q_b]``, ``goal = [q_b, q_a]``.

        Args:
            current: (B, 6) or (6,) [rad].
            goal: (B, 6) or (6,) [rad].
            corners: (K, 8, 3) shared by the batch, or (B, K, 8, 3) [m].
            box_mask: (B, K) bool for padded ``corners``; default all present.
            human: (B, H, 3) or (H, 3) [m] or None.

        Returns:
            (B, 6) or (6,) [rad], float64.

        Raises:
            InputError: ``human`` is missing for a model with human nodes, given to
                one without, or has another number of joints than the model's.
        """
        self._check_human(human)
        current = np.asarray(current, dtype=np.float32)
        single = current.ndim == 1
        current_t = torch.from_numpy(np.atleast_2d(current))
        goal_t = torch.from_numpy(np.atleast_2d(np.asarray(goal, dtype=np.float32)))
        batch = current_t.shape[0]
        shared, shared_mask = self._shared(corners, box_mask, human, batch)
        plan = self._plan(shared, shared_mask, batch)
        own = self.features(current_t, goal_t, current_t.new_zeros(batch, 0, 8, 3))
        out = self._propagate_planned(own, plan, current_t, goal_t).double().numpy()
        return out[0] if single else out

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

    def _plan(self, shared: torch.Tensor, shared_mask: torch.Tensor, batch: int) -> dict[str, Any]:
        """What :meth:`propagate_grouped` computes from the shared nodes alone, per layer,
        cached until the workspace or the weights change (inference only)."""
        version = tuple(p._version for p in self.parameters())  # bumped by every in-place update
        key = (self._shared_serial, batch, version)
        if self._plan_cache is not None and self._plan_cache["key"] == key:
            return self._plan_cache
        groups = shared.shape[0]
        group = torch.zeros(batch, dtype=torch.long) if groups == 1 else torch.arange(batch)
        present = shared_mask.to(shared.dtype).unsqueeze(-1)
        chain, inv_sqrt, own_scale = self._normalisation(present, group)
        sums, g = [], shared
        for conv in self.convs:
            gw = g @ conv.weight.T
            sums.append((present * gw).sum(dim=1, keepdim=True)[group])
            g = torch.relu(own_scale * gw + conv.bias)
        self._plan_cache = {
            "key": key, "chain": chain, "inv_sqrt": inv_sqrt, "own_scale": own_scale, "sums": sums,
            "readout": (present * g).sum(dim=1)[group],
        }
        return self._plan_cache

    def _propagate_planned(self, own: torch.Tensor, plan: dict[str, Any], current: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        h = own
        for conv, incoming in zip(self.convs, plan["sums"]):
            xw = h @ conv.weight.T
            joints = torch.bmm(plan["chain"], xw[:, :JOINTS]) + plan["inv_sqrt"] * (xw[:, JOINTS:].sum(dim=1, keepdim=True) + incoming)
            h = torch.relu(torch.cat([joints, plan["own_scale"] * xw[:, JOINTS:]], dim=1) + conv.bias)
        return self._head(h.sum(dim=1) + plan["readout"], h, current, goal)

    def _shared(self, corners, box_mask, human, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Obstacle / human node features and mask, (G, M, F) and (G, M), cached for the last
        workspace seen; G = 1 when the whole batch shares one workspace."""
        corners = np.asarray(corners, dtype=np.float32)
        human_np = None if human is None else np.asarray(human, dtype=np.float32)
        mask_np = None if box_mask is None else np.asarray(box_mask, dtype=bool)
        key = b"|".join(
            [corners.tobytes(), str(corners.shape).encode(), b"" if mask_np is None else mask_np.tobytes(),
             b"" if human_np is None else human_np.tobytes() + str(human_np.shape).encode(), str(batch).encode()]
        )
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1], self._cache[2]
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
        shared = self.features(zeros, zeros, corners_t, human_t)[:, own:].contiguous()
        humans = 0 if human_t is None else human_t.shape[1]
        self._cache = (key, shared, node_mask(mask_t, humans)[:, own:].contiguous())
        self._shared_serial += 1
        return self._cache[1], self._cache[2]


def straight_step(current: torch.Tensor, goal: torch.Tensor, step: float) -> torch.Tensor:
    """The step from ``current`` toward ``goal`` of Euclidean length ``min(step, |goal - current|)``; (B, 6)."""
    delta = goal - current
    norm = delta.norm(dim=-1, keepdim=True)
    return delta * torch.clamp(step / norm.clamp_min(1e-12), max=1.0)


# --- checkpoints -------------------------------------------------------------------


def sha256_file(path: str | os.PathLike) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def save_checkpoint(path: str | os.PathLike, model: KGNet, **fields: Any) -> None:
    """Write a ``kgp-model/1`` checkpoint atomically (write, then rename).

    ``fields`` adds the other keys of :data:`kgp.formats.CHECKPOINT_KEYS`
    (optimizer, epoch, losses, dataset, training, rng); they must be tensors,
    dicts, lists, str, int, float, bool or None so ``weights_only`` loading works.
    """
    from kgp import __version__

    state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
    payload = {
        "format": MODEL_FORMAT,
        "kgp_version": __version__,
        "robot": model.config.robot,
        "config": model.config.to_dict(),
        "state_dict": state,
        **fields,
    }
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


def load_checkpoint(path: str | os.PathLike, robot: str | None = "ur5e") -> dict[str, Any]:
    """Read a checkpoint dict with ``torch.load(weights_only=True)``.

    Raises:
        FormatError: the file is missing, not a kgp checkpoint, truncated, or for
            another robot than ``robot`` (None skips that check).
    """
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: no such checkpoint file")
    try:
        with warnings.catch_warnings():  # torch warns about a pickle protocol before refusing it; the line below says it
            warnings.simplefilter("ignore")
            data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - torch raises many kinds for a bad file
        detail = str(exc).splitlines()[0][:160] if str(exc) else ""
        reason = f"{exc.__class__.__name__}: {detail}" if detail else exc.__class__.__name__
        raise FormatError(
            f"{path}: not a readable kgp checkpoint ({MODEL_FORMAT}); the file is truncated, corrupt "
            f"or of another kind ({reason})"
        ) from None
    if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise FormatError(f"{path}: not a kgp checkpoint: format is {found!r}, expected {MODEL_FORMAT!r}")
    missing = [k for k in CHECKPOINT_REQUIRED if k not in data]
    if missing:
        raise FormatError(f"{path}: kgp checkpoint lacks key(s) {', '.join(missing)}")
    if not isinstance(data["config"], dict) or not isinstance(data["state_dict"], dict) or not isinstance(data["robot"], str):
        raise FormatError(f"{path}: kgp checkpoint's config and state_dict must be mappings and robot a name; the file is damaged")
    if robot is not None and data["robot"] != robot:
        raise FormatError(f"{path}: checkpoint was trained for robot {data['robot'][:40]!r}; this needs {robot!r}")
    return data


#: Largest network a checkpoint may describe (the shipped one is 64 wide, 3 deep).
MAX_HIDDEN, MAX_LAYERS = 4096, 64


def model_from_checkpoint(data: dict[str, Any], source: str = "<checkpoint>") -> KGNet:
    """Rebuild the network from a loaded checkpoint dict."""
    try:
        config = ModelConfig.from_dict(data["config"])
        if not (config.hidden <= MAX_HIDDEN and config.layers <= MAX_LAYERS):  # a damaged size must not allocate gigabytes
            raise ValueError(f"hidden {config.hidden!r} and layers {config.layers!r} must be at most {MAX_HIDDEN} and {MAX_LAYERS}")
        model = KGNet(config)
        model.load_state_dict(data["state_dict"])
    except (TypeError, ValueError, KeyError, RuntimeError, AttributeError, OverflowError, InputError) as exc:
        raise FormatError(f"{source}: checkpoint config or weights do not fit a KGNet: {str(exc).splitlines()[0][:200]}") from None
    if not all(bool(torch.isfinite(t).all()) for t in model.state_dict().values() if t.is_floating_point()):
        raise FormatError(f"{source}: checkpoint weights hold NaN or infinity; the file is damaged")
    return model.eval()


def load_model(path: str | os.PathLike, robot: str | None = "ur5e") -> KGNet:
    """The trained :class:`KGNet` in ``path``, in eval mode on the CPU."""
    return model_from_checkpoint(load_checkpoint(path, robot), str(path))
