"""The graph constructor (KG-Planner Sec. IV-A): workspace state -> graph.

Node layout of one graph, fixed so that node ``m`` always means the same thing::

    [0, 6)              current joint values  q_1 .. q_6
    [6, 12)             goal joint values     g_1 .. g_6
    [12, 12 + 8K)       obstacle corners, obstacle-major (obstacle k's 8 points, Workspace.corners: a box's
                        corners; a cylinder's or sphere's bounding-box corners, kgp.world.obstacles.ROUND_CORNERS)
    [12 + 8K, N)        human-arm joints (xyz), H of them; N = 12 + 8K + H

Edges (the paper's directional adjacency). Information flows *into* the current
joint nodes and never out of them:

* current joint i <-> current joint i+1 (the kinematic chain, both ways);
* every goal node -> every current joint node;
* every obstacle corner / human node -> every current joint node.

Matrix convention. The matrix the network multiplies with, ``H' = A_hat H W``,
has one *row per receiving node*: ``A[m, j] = 1`` means node ``m`` aggregates
node ``j``. (The paper's figure draws the transpose: a dot at row = sender,
column = receiver.) So joint rows are dense and goal / obstacle / human rows hold
only their self-loop: those nodes keep a per-node transform of their own feature.

Normalisation (Kipf & Welling 2017; the paper's Eq. 2):
``A_hat = D~^-1/2 (A + I) D~^-1/2`` with ``D~_mm = sum_i (A + I)_mi`` (row sums of
this receiving matrix: in-degree + 1), or, for the ``paper`` archs, the paper's
``D~`` as written over its sender-row matrix: the column sums here (out-degree + 1:
7 for a goal / obstacle / human node, 2 or 3 for a joint).

Padding. Workspaces differ in box count, so a batch is padded to the largest K
with a box mask; padded nodes get no edges (rows and columns zero, self-loop
kept so the degree stays positive) and are masked out of the read-out.

Node features (``FEATURES``):

* ``paper``: no embedding, zero-padded to width 3: joint / goal nodes ``[q, 0, 0]``,
  obstacle and human nodes ``[x, y, z]`` [rad], [m].
* ``rich-near``: ``rich`` plus 5 channels 13-17 that :mod:`kgp.model.near` fills on the joint and goal
  nodes with what each link has near it at that configuration (zero here and on the obstacle nodes).
* ``rich``: width 13: channels 0-2 ``[sin q, cos q, q / pi]`` for joint and goal nodes
  and ``(xyz - mean) / std`` (dataset statistics) for obstacle / human nodes;
  3-8 one-hot joint index (joint and goal nodes); 9-11 flags goal / obstacle / human;
  12 ``(g_i - q_i) / pi`` on current joint node i (not wrapped: the joints are limited
  to [-pi, pi], so the way from -3 to 3 rad leads through 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

#: Number of current-joint nodes (and of goal-joint nodes).
JOINTS = 6
#: Corners per box obstacle.
CORNERS = 8
#: Index of the first obstacle node.
FIRST_OBSTACLE = 2 * JOINTS
#: Node-feature kinds and their widths.
FEATURES: dict[str, int] = {"paper": 3, "rich": 13, "rich-near": 18}


def node_count(boxes: int, humans: int = 0) -> int:
    """Nodes of a graph with ``boxes`` (padded) boxes and ``humans`` human joints."""
    return FIRST_OBSTACLE + CORNERS * boxes + humans


def structure(boxes: int, humans: int = 0) -> torch.Tensor:
    """The binary adjacency ``A`` (no self-loops) of a graph with every node present.

    Row = receiving node. Shape (N, N), float64, N = :func:`node_count`.
    """
    n = node_count(boxes, humans)
    a = torch.zeros(n, n, dtype=torch.float64)
    chain = torch.arange(JOINTS - 1)
    a[chain, chain + 1] = 1.0
    a[chain + 1, chain] = 1.0
    a[:JOINTS, JOINTS:] = 1.0  # goal, obstacle and human nodes -> every current joint
    return a


def node_mask(box_mask: torch.Tensor, humans: int = 0) -> torch.Tensor:
    """Which nodes exist: (B, K) bool box mask -> (B, N) bool."""
    batch, boxes = box_mask.shape
    fixed = torch.ones(batch, FIRST_OBSTACLE, dtype=torch.bool, device=box_mask.device)
    corners = box_mask.to(torch.bool).repeat_interleave(CORNERS, dim=1)
    human = torch.ones(batch, humans, dtype=torch.bool, device=box_mask.device)
    return torch.cat([fixed, corners, human], dim=1)


def normalized_adjacency(box_mask: torch.Tensor, humans: int = 0, dtype: torch.dtype = torch.float32,
                         degree: str = "receivers") -> torch.Tensor:
    """``D~^-1/2 (A + I) D~^-1/2`` for each graph of a padded batch.

    Args:
        box_mask: which of the K box slots hold a box, (B, K) bool.
        humans: human-arm joint nodes per graph.
        degree: ``receivers``: ``D~`` from the row sums of this receiving matrix (each node's
            in-degree + 1); ``senders``: from its column sums (out-degree + 1), the paper's
            ``D~_mm = sum_i A~_mi`` over its sender-row matrix (:class:`kgp.learning.archs.Arch`).

    Returns:
        (B, N, N); row = receiving node. Padded nodes keep only their self-loop.
    """
    batch, boxes = box_mask.shape
    present = node_mask(box_mask, humans).to(torch.float64)
    a = structure(boxes, humans).to(box_mask.device)
    a = a.unsqueeze(0) * present[:, :, None] * present[:, None, :]
    a_tilde = a + torch.eye(a.shape[-1], dtype=a.dtype, device=a.device)
    inv_sqrt = a_tilde.sum(dim=-1 if degree == "receivers" else -2).rsqrt()
    return (inv_sqrt[:, :, None] * a_tilde * inv_sqrt[:, None, :]).to(dtype)


@dataclass(frozen=True)
class FeatureStats:
    """Statistics that normalise obstacle / human positions for ``rich`` features.

    Attributes:
        mean: per-axis mean of obstacle corner positions [m], (3,).
        std: per-axis standard deviation [m], (3,), all > 0.
    """

    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    std: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @classmethod
    def from_corners(cls, corners: np.ndarray) -> FeatureStats:
        """Stats of corner positions (..., 3) [m]."""
        points = np.asarray(corners, dtype=float).reshape(-1, 3)
        if len(points) == 0:
            return cls()
        std = np.maximum(points.std(axis=0), 1e-3)
        return cls(tuple(float(v) for v in points.mean(axis=0)), tuple(float(v) for v in std))


def node_features(
    current: torch.Tensor,
    goal: torch.Tensor,
    corners: torch.Tensor,
    human: torch.Tensor | None = None,
    kind: str = "paper",
    stats: FeatureStats = FeatureStats(),
) -> torch.Tensor:
    """Node features of a batch of graphs.

    Args:
        current: current configurations [rad], (B, 6).
        goal: goal configurations [rad], (B, 6).
        corners: obstacle corners [m], (B, K, 8, 3); padded boxes may hold anything finite.
        human: human-arm joint positions [m], (B, H, 3), or None.
        kind: a key of :data:`FEATURES`.
        stats: normalisation of positions (``rich`` only).

    Returns:
        (B, N, F) with F = ``FEATURES[kind]``, nodes in the module's layout.
    """
    batch = current.shape[0]
    points = corners.reshape(batch, -1, 3)
    if human is not None:
        points = torch.cat([points, human.to(points.dtype)], dim=1)
    if kind == "paper":
        joints = torch.stack([current, goal], dim=1).reshape(batch, 2 * JOINTS, 1)
        joints = torch.nn.functional.pad(joints, (0, 2))
        return torch.cat([joints, points.to(joints.dtype)], dim=1)
    if kind not in ("rich", "rich-near"):
        raise ValueError(f"unknown feature kind {kind!r}; allowed: {', '.join(FEATURES)}")
    dtype = current.dtype
    width = FEATURES[kind]
    q = torch.stack([current, goal], dim=1).reshape(batch, 2 * JOINTS)
    out = current.new_zeros(batch, node_count(0) + points.shape[1], width)
    out[:, :FIRST_OBSTACLE, 0] = torch.sin(q)
    out[:, :FIRST_OBSTACLE, 1] = torch.cos(q)
    out[:, :FIRST_OBSTACLE, 2] = q / math.pi
    eye = torch.eye(JOINTS, dtype=dtype, device=current.device)
    out[:, :JOINTS, 3:9] = eye
    out[:, JOINTS:FIRST_OBSTACLE, 3:9] = eye
    out[:, JOINTS:FIRST_OBSTACLE, 9] = 1.0
    out[:, :JOINTS, 12] = (goal - current) / math.pi
    mean = torch.tensor(stats.mean, dtype=dtype, device=current.device)
    std = torch.tensor(stats.std, dtype=dtype, device=current.device)
    obstacle_nodes = corners.shape[1] * CORNERS
    out[:, FIRST_OBSTACLE:, 0:3] = (points.to(dtype) - mean) / std
    out[:, FIRST_OBSTACLE : FIRST_OBSTACLE + obstacle_nodes, 10] = 1.0
    out[:, FIRST_OBSTACLE + obstacle_nodes :, 11] = 1.0
    return out


@dataclass(frozen=True)
class Graph:
    """A padded batch of workspace graphs.

    Attributes:
        features: node features, (B, N, F).
        adjacency: normalised adjacency, row = receiving node, (B, N, N).
        mask: which nodes exist, (B, N) bool.
    """

    features: torch.Tensor
    adjacency: torch.Tensor
    mask: torch.Tensor


def build_graph(
    current,
    goal,
    corners,
    box_mask=None,
    human=None,
    kind: str = "paper",
    stats: FeatureStats = FeatureStats(),
    dtype: torch.dtype = torch.float32,
    degree: str = "receivers",
) -> Graph:
    """Build a padded batch of graphs (the paper's Delta_con).

    Args:
        current: (B, 6) [rad]; goal: (B, 6) [rad].
        corners: (B, K, 8, 3) [m] (or (K, 8, 3), shared by the batch).
        box_mask: (B, K) bool, default all boxes present.
        human: (B, H, 3) [m] or None.

    Returns:
        :class:`Graph` with N = 12 + 8K + H nodes.
    """
    current = torch.as_tensor(current, dtype=dtype)
    goal = torch.as_tensor(goal, dtype=dtype)
    corners = torch.as_tensor(corners, dtype=dtype)
    if corners.dim() == 3:
        corners = corners.unsqueeze(0).expand(current.shape[0], -1, -1, -1)
    if box_mask is None:
        box_mask = torch.ones(corners.shape[:2], dtype=torch.bool)
    box_mask = torch.as_tensor(box_mask, dtype=torch.bool)
    humans = 0
    if human is not None:
        human = torch.as_tensor(human, dtype=dtype)
        humans = human.shape[1]
    features = node_features(current, goal, corners, human, kind, stats)
    return Graph(features, normalized_adjacency(box_mask, humans, dtype, degree), node_mask(box_mask, humans))
