"""The planner's forward pass without torch: :meth:`kgp.model.KGNet.predict`'s fast path.

A planning step asks the network for one (kg-a) or two (kg-b) next configurations. The network
is small (12 joint / goal nodes per graph, hidden 64, 3 layers), so torch's per-operator cost
(several microseconds each, dozens of operators per call) outweighs the arithmetic (about 0.1 M
multiply-adds per graph). Here the same computation runs as one compiled float32 numba call on
arrays read out of the module once (measured in docs/model.md "Inference": B = 2 about 12x faster
than torch; a float32 numpy version of the same arrays was about 1.5x slower than the kernel's
whole ``predict``, its ~35 operators at ~1 microsecond each):

- **Per set of weights** (:class:`Weights`, :func:`read_weights`): every layer's ``W^T`` and bias,
  the first layer split into what the per-step channels multiply (``sin q, cos q, q / pi`` and the
  goal offset of ``rich``; ``q`` of ``paper``) and what the fixed channels add (joint index and
  node-type flags are the same for every query), and the output layer arranged so that the sum
  read-out and the joint read-out are one product over the 12 own nodes.
- **Per workspace** (:class:`Plan`, :func:`shared_plan`, cached by :mod:`kgp.model.memory`): the
  12 x 12 block of ``A_hat`` among a graph's own nodes, what the obstacle / human nodes add to
  every layer (with the bias), and their part of the read-out.
- **Per call** (:func:`forward`): the own nodes' per-step features (the only part of
  :func:`kgp.learning.graph.node_features` that changes between steps), K layers of
  ``ReLU(M (H W) + offset)``, the output layer.

It agrees with the torch path to float32 rounding (tests/test_inference.py: at most 1e-5 rad on
seeded random queries, every arch and the shipped models). Torch stays the training path and the
reference; :func:`supported` says which networks this covers (float32 weights on the CPU, the
``paper`` and ``rich`` features), the others run through torch. ``KGP_TORCH_INFERENCE=1`` in the
environment makes new networks use torch here too (for comparisons); ``KGNet.fast_inference``
switches one network.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
import torch
from numba import njit

from kgp.learning.graph import JOINTS

#: Set to 1 (anything but empty or 0) to run every new network's ``predict`` through torch.
TORCH_INFERENCE_ENV = "KGP_TORCH_INFERENCE"
#: Feature kinds the fast path computes.
COVERED_FEATURES = ("paper", "rich", "rich-near")


def torch_inference_forced() -> bool:
    """Whether the environment asks for torch inference (:data:`TORCH_INFERENCE_ENV`)."""
    return os.environ.get(TORCH_INFERENCE_ENV, "").strip() not in ("", "0")


def supported(model: torch.nn.Module) -> bool:
    """Whether :func:`forward` computes this network: float32 weights on the CPU, covered features."""
    if model.config.spec.features not in COVERED_FEATURES:
        return False
    return all(p.dtype == torch.float32 and p.device.type == "cpu" for p in model.parameters())


@dataclass(frozen=True)
class Weights:
    """A network's weights in the fast path's layout, float32 (read once per set of weights).

    Attributes:
        key: ``KGNet.weights_version()`` of the module when they were read.
        features: ``paper`` or ``rich``.
        first: the first layer's weights on the per-step channels, (V, H): V = 4 for ``rich``
            (``sin q, cos q, q / pi``, goal offset), 1 for ``paper`` (``q``).
        fixed: what the fixed channels (joint index, goal flag) add to the first layer, (12, H).
        layers: ``W^T`` of layers 2..K, (K - 1, H, H).
        biases: every layer's bias, each (H,).
        head: the output layer over the 12 own nodes' last embeddings flattened, (12 H, 6):
            the sum read-out's weights on every node plus, with the joint read-out, joint i's own.
        readout: the sum read-out's weights, (H, 6) (applied to the shared nodes' sum per workspace).
        head_bias: (6,).
        shared_first: the first layer's weights on an obstacle / human node's position channels, (3, H).
        obstacle_flag, human_flag: what the node-type flags add to an obstacle / human node's first
            layer, (H,) each (zero for ``paper``).
        mean, std: the position normalisation of ``rich`` [m], (3,) each (0 and 1 for ``paper``).
        near_first: the first layer's weights on a ``rich-near`` network's near channels (:mod:`kgp.model.near`),
            (C, H); C = 0 for the other features.
        senders: the arch's ``D~`` (:attr:`kgp.learning.archs.Arch.degree` is ``senders``).
        residual, straight_prior: :class:`kgp.learning.archs.Arch` flags; step [rad].
    """

    key: tuple
    features: str
    first: np.ndarray
    fixed: np.ndarray
    layers: np.ndarray
    biases: tuple[np.ndarray, ...]
    head: np.ndarray
    readout: np.ndarray
    head_bias: np.ndarray
    shared_first: np.ndarray
    obstacle_flag: np.ndarray
    human_flag: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    near_first: np.ndarray
    senders: bool
    residual: bool
    straight_prior: bool
    step: float


def read_weights(model: torch.nn.Module, key: tuple | None = None) -> Weights:
    """The fast path's :class:`Weights` of a :class:`kgp.model.KGNet` (float32, CPU)."""
    spec = model.config.spec
    with torch.no_grad():
        mats = [conv.weight.detach().numpy().astype(np.float32) for conv in model.convs]  # (H, F) each
        biases = tuple(conv.bias.detach().numpy().astype(np.float32).copy() for conv in model.convs)
        out_w = model.output.weight.detach().numpy().astype(np.float32)  # (6, R)
        out_b = model.output.bias.detach().numpy().astype(np.float32).copy()
    w1 = mats[0]
    hidden = w1.shape[0]
    fixed = np.zeros((2 * JOINTS, hidden), dtype=np.float32)
    zero = np.zeros(hidden, dtype=np.float32)
    near = np.ascontiguousarray(w1[:, 13:].T) if spec.features == "rich-near" else np.zeros((0, hidden), np.float32)
    if spec.features in ("rich", "rich-near"):
        first = np.ascontiguousarray(w1[:, [0, 1, 2, 12]].T)
        fixed[:JOINTS] = w1[:, 3:9].T  # one-hot joint index (graph.node_features' channels 3-8)
        fixed[JOINTS:] = w1[:, 3:9].T + w1[:, 9]  # goal nodes: the same index and the goal flag
        flags = (w1[:, 10].copy(), w1[:, 11].copy())
        stats = model.config.stats
        mean, std = np.asarray(stats.mean, np.float32), np.asarray(stats.std, np.float32)
    else:
        first = np.ascontiguousarray(w1[:, :1].T)
        flags, mean, std = (zero, zero), np.zeros(3, np.float32), np.ones(3, np.float32)
    readout = np.ascontiguousarray(out_w[:, :hidden].T)  # (H, 6)
    head = np.tile(readout, (2 * JOINTS, 1))  # every own node enters the sum read-out
    if spec.joint_readout:
        head[: JOINTS * hidden] += out_w[:, hidden:].T  # joint i's embedding, concatenated in joint order
    return Weights(
        key=model.weights_version() if key is None else key, features=spec.features, first=first, fixed=fixed,
        layers=np.ascontiguousarray(np.stack([m.T for m in mats[1:]]) if len(mats) > 1 else np.zeros((0, hidden, hidden), np.float32)),
        biases=biases, head=np.ascontiguousarray(head),
        readout=readout, head_bias=out_b, shared_first=np.ascontiguousarray(w1[:, :3].T), obstacle_flag=flags[0],
        human_flag=flags[1], mean=mean, std=std, near_first=near, senders=spec.degree == "senders", residual=spec.residual,
        straight_prior=spec.straight_prior, step=float(model.config.step),
    )


@dataclass(frozen=True)
class Plan:
    """What the shared (obstacle / human) nodes contribute, per workspace of the batch (G = 1 or B rows), float32.

    Attributes:
        key: what the plan was computed for (workspace, arm, batch size, weights).
        mixing: the own nodes' block of ``A_hat``, (G, 12, 12): the chain part among the joints,
            every goal node's weight in a joint row, a goal node's self-loop.
        offsets: per layer, what the shared nodes add to each own node's pre-activation plus the
            bias, (K, G, 12, H).
        head_offset: the shared nodes' part of the output layer plus its bias, (G, 6), float64.
    """

    key: tuple
    mixing: np.ndarray
    offsets: np.ndarray
    head_offset: np.ndarray


#: The joint chain with self-loops, (6, 6), and each joint's degree within it (kgp.model.layers).
_CHAIN = np.eye(JOINTS, dtype=np.float32) + np.eye(JOINTS, k=1, dtype=np.float32) + np.eye(JOINTS, k=-1, dtype=np.float32)
_CHAIN_DEGREE = _CHAIN.sum(axis=1)


def shared_plan(weights: Weights, corners, box_mask, human, batch: int, key: tuple) -> Plan:
    """The fast path's :class:`Plan` for one workspace, in float32 numpy.

    The same quantities as :meth:`kgp.model.memory.SharedNodes.plan` (the obstacle / human nodes'
    features of :func:`kgp.learning.graph.node_features`, the closed-form normalisation of
    :func:`kgp.model.layers.normalisation`, each layer's sum over the present shared nodes), without
    torch: about 0.11 ms instead of 0.3-0.4 ms (ws01, hidden 64), which a planner pays whenever the workspace or the
    worker's arm changes (every query of a benchmark that cycles through workspaces, every dynamic re-plan).

    Args:
        corners: (K, 8, 3) or (B, K, 8, 3) [m]; box_mask: None, (K,) or (B, K) bool;
        human: None, (H, 3) or (B, H, 3) [m]; batch: B; key: stored as :attr:`Plan.key`.

    Returns:
        a plan with G = 1 rows when the batch shares one workspace, else G = B.
    """
    corners = np.asarray(corners, dtype=np.float32)
    human = None if human is None else np.asarray(human, dtype=np.float32)
    mask = None if box_mask is None else np.asarray(box_mask, dtype=bool)
    per_graph = corners.ndim == 4 or (human is not None and human.ndim == 3) or (mask is not None and mask.ndim == 2)
    groups = batch if per_graph else 1
    boxes = corners.shape[-3]
    points = np.broadcast_to(corners, (groups, boxes) + corners.shape[-2:]).reshape(groups, -1, 3)
    present = np.ones((groups, boxes), dtype=bool) if mask is None else np.broadcast_to(mask, (groups, boxes))
    present = np.repeat(present, corners.shape[-2], axis=1)
    first = (points - weights.mean) / weights.std @ weights.shared_first + weights.obstacle_flag
    if human is not None:
        arm = np.broadcast_to(human, (groups,) + human.shape[-2:])
        first = np.concatenate([first, (arm - weights.mean) / weights.std @ weights.shared_first + weights.human_flag], axis=1)
        present = np.concatenate([present, np.ones(arm.shape[:2], dtype=bool)], axis=1)
    weight = present.astype(np.float32)[:, :, None]  # (G, M, 1)
    if weights.senders:  # the paper's D~: a joint sends along the chain only, a shared node to the 6 joints
        degrees, other = np.broadcast_to(_CHAIN_DEGREE, (groups, JOINTS)), np.float32(1 + JOINTS)
    else:
        degrees, other = _CHAIN_DEGREE + (JOINTS + weight.sum(axis=1)), np.float32(1)  # (G, 6)
    inv_sqrt = (1.0 / np.sqrt(degrees)).astype(np.float32)
    to_shared = inv_sqrt / np.sqrt(other)  # a shared or goal node's weight in joint row i, (G, 6)
    mixing = np.zeros((groups, 2 * JOINTS, 2 * JOINTS), dtype=np.float32)
    mixing[:, :JOINTS, :JOINTS] = _CHAIN * inv_sqrt[:, :, None] * inv_sqrt[:, None, :]
    mixing[:, :JOINTS, JOINTS:] = to_shared[:, :, None]
    mixing[:, JOINTS:, JOINTS:] = np.eye(JOINTS, dtype=np.float32) / other
    offsets = np.empty((len(weights.biases), groups, 2 * JOINTS, weights.fixed.shape[1]), dtype=np.float32)
    g = first
    for layer, bias in enumerate(weights.biases):
        gw = g if layer == 0 else g @ weights.layers[layer - 1]
        offsets[layer, :, :JOINTS] = to_shared[:, :, None] * (weight * gw).sum(axis=1)[:, None, :] + bias
        offsets[layer, :, JOINTS:] = bias
        g = np.maximum(gw / other + bias, 0.0)
    readout = (weight * g).sum(axis=1).astype(np.float64)  # (G, H)
    head_offset = readout @ weights.readout.astype(np.float64) + weights.head_bias  # float64 like the kernel's accumulator
    return Plan(key, mixing, offsets, np.ascontiguousarray(head_offset))


def forward(weights: Weights, plan: Plan, current: np.ndarray, goal: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
    """:meth:`KGNet._propagate_planned` and ``_head`` for a batch, in one compiled float32 call.

    Args:
        weights: :func:`read_weights` of the network.
        plan: :func:`shared_plan` for this workspace (B rows, or 1 shared by the batch).
        current: (B, 6) [rad]; goal: (B, 6) [rad] (float32; others are converted).
        extra: a ``rich-near`` network's near channels of the 12 own nodes, (B, 12, C) (:mod:`kgp.model.near`);
            None for the others.

    Returns:
        next configurations (B, 6), float32 [rad].
    """
    current = np.ascontiguousarray(current, dtype=np.float32)
    goal = np.ascontiguousarray(goal, dtype=np.float32)
    channels = weights.near_first.shape[0]
    if (extra is None) != (channels == 0):
        raise ValueError(f"this network reads {channels} near channels per node; extra= must {'' if channels else 'not '}hold them")
    extra = np.zeros((len(current), 2 * JOINTS, 0), np.float32) if extra is None else np.ascontiguousarray(extra, dtype=np.float32)
    return _forward(current, goal, extra, *kernel_arguments(weights, plan))


def kernel_arguments(weights: Weights, plan: Plan) -> tuple:
    """What :func:`_forward` takes after the configurations and the near channels, for compiled code that calls it
    itself."""
    return (weights.near_first, weights.features != "paper", weights.first, weights.fixed, weights.layers, plan.mixing, plan.offsets,
            weights.head, plan.head_offset, weights.residual, weights.straight_prior, weights.step)


@njit(cache=True)
def _forward(current, goal, extra, near_first, rich, first, fixed, layers, mixing, offsets, head, head_offset, residual, straight, step):
    """The kernel of :func:`forward`; shapes as in :class:`Weights` and :class:`Plan`.

    Plain loops in float32: with B = 1 or 2 graphs of 12 own nodes, numpy's and torch's per-call
    cost would dominate the ~0.1 M multiply-adds per graph. The output layer (768 products for
    hidden 64 with the joint read-out) accumulates in float64: summed in float32 one after another,
    it was 3-4x farther from a float64 evaluation than torch's float32 (the archs that predict
    ``q_next`` itself); in float64 it is nearer than torch's. A ReLU zero skips its row of the next
    product (adding 0 * w changes nothing: the weights are finite, checked at load).
    """
    batch, nodes, hidden = current.shape[0], fixed.shape[0], fixed.shape[1]
    pi = np.float32(math.pi)
    step32 = np.float32(step)
    out = np.empty((batch, JOINTS), dtype=np.float32)
    acc = np.empty(JOINTS, dtype=np.float64)
    xw = np.empty((nodes, hidden), dtype=np.float32)
    h = np.empty((nodes, hidden), dtype=np.float32)
    channels = np.zeros(first.shape[0], dtype=np.float32)
    for b in range(batch):
        row = b if mixing.shape[0] > 1 else 0
        for n in range(nodes):  # first layer: the fixed channels' part, then the per-step channels'
            joint = n % JOINTS
            value = current[b, joint] if n < JOINTS else goal[b, joint]
            if rich:  # graph.node_features: sin q, cos q, q / pi, goal offset on the joint nodes
                channels[0], channels[1], channels[2] = np.sin(value), np.cos(value), value / pi
                channels[3] = (goal[b, joint] - current[b, joint]) / pi if n < JOINTS else np.float32(0.0)
            else:  # paper: [q, 0, 0]
                channels[0] = value
            xw[n] = fixed[n]
            for k in range(channels.shape[0]):
                for c in range(hidden):
                    xw[n, c] += channels[k] * first[k, c]
            for k in range(near_first.shape[0]):  # a rich-near network's channels of this node (kgp.model.near)
                a = extra[b, n, k]
                if a != 0.0:
                    for c in range(hidden):
                        xw[n, c] += a * near_first[k, c]
        for layer in range(offsets.shape[0]):
            if layer:
                for n in range(nodes):
                    xw[n] = 0.0
                    for k in range(hidden):
                        a = h[n, k]
                        if a != 0.0:
                            for c in range(hidden):
                                xw[n, c] += a * layers[layer - 1, k, c]
            for n in range(nodes):  # H = ReLU(M (X W) + offset)
                h[n] = offsets[layer, row, n]
                for m in range(nodes):
                    a = mixing[row, n, m]
                    if a != 0.0:
                        for c in range(hidden):
                            h[n, c] += a * xw[m, c]
                for c in range(hidden):
                    if h[n, c] < 0.0:
                        h[n, c] = 0.0
        for o in range(JOINTS):
            acc[o] = head_offset[row, o]
        for n in range(nodes):
            for c in range(hidden):
                a = np.float64(h[n, c])
                if a != 0.0:
                    for o in range(JOINTS):
                        acc[o] += a * head[n * hidden + c, o]
        for o in range(JOINTS):
            out[b, o] = acc[o]
        if residual:
            norm = np.float32(0.0)
            for o in range(JOINTS):
                norm += (goal[b, o] - current[b, o]) ** 2
            scale = min(step32 / max(np.sqrt(norm), np.float32(1e-12)), np.float32(1.0))
            for o in range(JOINTS):
                out[b, o] = current[b, o] + step32 * out[b, o]
                if straight:  # layers.straight_step
                    out[b, o] += (goal[b, o] - current[b, o]) * scale
    return out


__all__ = ["COVERED_FEATURES", "Plan", "TORCH_INFERENCE_ENV", "Weights", "forward", "kernel_arguments", "read_weights",
           "shared_plan", "supported", "torch_inference_forced"]
