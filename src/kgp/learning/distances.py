"""Differentiable signed distances (torch) from points to obstacles, and the obstacles as arrays.

:func:`obstacle_signed_distance` is exact for boxes, solid cylinders and balls (negative inside);
:func:`obstacle_arrays` packs workspaces' obstacles into the padded arrays the clearance penalty
(:mod:`kgp.learning.clearance`) and the repair's kernels (:mod:`kgp.planner.repair`) read.
"""

from __future__ import annotations

import numpy as np
import torch

from kgp.errors import InputError

#: Codes of :func:`obstacle_arrays`' ``kind``: the obstacle's shape.
BOX, CYLINDER, SPHERE = 0, 1, 2
_KINDS = {"box": BOX, "cylinder": CYLINDER, "sphere": SPHERE}


def box_signed_distance(points: torch.Tensor, centre: torch.Tensor, rotation: torch.Tensor, half: torch.Tensor) -> torch.Tensor:
    """Signed distance [m] of points to boxes (negative inside).

    Shapes: points (B, P, 3); centre (B, K, 3), rotation (B, K, 3, 3) (box to
    world), half (B, K, 3) half-extents -> (B, P, K).
    """
    offset = points.unsqueeze(2) - centre.unsqueeze(1)  # (B, P, K, 3)
    local = (offset.unsqueeze(-2) @ rotation.unsqueeze(1)).squeeze(-2)  # R^T (x - c), as a row vector times R
    excess = local.abs() - half.unsqueeze(1)
    outside = excess.clamp(min=0.0).norm(dim=-1)
    inside = excess.max(dim=-1).values.clamp(max=0.0)
    return outside + inside


def obstacle_signed_distance(points: torch.Tensor, centre: torch.Tensor, rotation: torch.Tensor, half: torch.Tensor,
                             kind: torch.Tensor | None = None) -> torch.Tensor:
    """Signed distance [m] of points to boxes, solid cylinders and balls (negative inside: minus the depth).

    Shapes: points (B, P, 3); centre (B, K, 3), rotation (B, K, 3, 3) (shape to world), half (B, K, 3) as
    :func:`obstacle_arrays` gives them (a box's half extents; a cylinder's radius, radius, half length along its
    z; a ball's radius 3 times), kind (B, K) int (:data:`BOX`, :data:`CYLINDER`, :data:`SPHERE`; None: all
    boxes) -> (B, P, K). With boxes only the work is :func:`box_signed_distance`'s.
    """
    box = box_signed_distance(points, centre, rotation, half)
    if kind is None or not bool((kind != BOX).any()):
        return box
    offset = points.unsqueeze(2) - centre.unsqueeze(1)  # (B, P, K, 3)
    local = (offset.unsqueeze(-2) @ rotation.unsqueeze(1)).squeeze(-2)
    radius, half_length = half[..., 0].unsqueeze(1), half[..., 2].unsqueeze(1)
    radial = local[..., :2].norm(dim=-1) - radius
    axial = local[..., 2].abs() - half_length
    cylinder = torch.stack([radial.clamp(min=0.0), axial.clamp(min=0.0)], dim=-1).norm(dim=-1) + torch.maximum(radial, axial).clamp(max=0.0)
    ball = offset.norm(dim=-1) - radius
    kind = kind.unsqueeze(1)
    return torch.where(kind == SPHERE, ball, torch.where(kind == CYLINDER, cylinder, box))


def obstacle_arrays(workspaces) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(base (W, 3), centre (W, K, 3), rotation (W, K, 3, 3), half (W, K, 3), mask (W, K), kind (W, K) int64) of
    workspaces, padded; ``half`` is each obstacle's ``half_extents`` (a cylinder's radius, radius, half length)."""
    workspaces = list(workspaces)
    kmax = max((len(w.obstacles) for w in workspaces), default=0)
    base = np.zeros((len(workspaces), 3))
    centre = np.zeros((len(workspaces), kmax, 3))
    rotation = np.broadcast_to(np.eye(3), (len(workspaces), kmax, 3, 3)).copy()
    half = np.zeros((len(workspaces), kmax, 3))
    mask = np.zeros((len(workspaces), kmax), dtype=bool)
    kind = np.zeros((len(workspaces), kmax), dtype=np.int64)
    for i, workspace in enumerate(workspaces):
        base[i] = workspace.base
        for k, obstacle in enumerate(workspace.obstacles):
            centre[i, k], rotation[i, k], half[i, k], mask[i, k] = obstacle.center, obstacle.rotation, obstacle.half_extents, True
            kind[i, k] = _KINDS[obstacle.shape]
    return base, centre, rotation, half, mask, kind


def box_arrays(workspaces) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(base (W, 3), centre (W, K, 3), rotation (W, K, 3, 3), half (W, K, 3), mask (W, K)) of workspaces of boxes, padded.

    A workspace with a cylinder or a sphere is refused (one line): these arrays would stand for it by its
    bounding boxes; :func:`obstacle_arrays` adds the shapes' ``kind``.
    """
    workspaces = list(workspaces)
    for workspace in workspaces:
        for obstacle in workspace.obstacles:
            if obstacle.shape != "box":
                raise InputError(f"workspace {workspace.name!r}: obstacle {obstacle.name!r} is a {obstacle.shape}; "
                                 "this clearance penalty takes boxes only (kgp.learning.distances.obstacle_arrays takes every shape)")
    return obstacle_arrays(workspaces)[:5]


def segment_distance(points: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Distance [m] from points (B, P, 3) to segments from ``a`` to ``b`` (B, S, 3); (B, P, S)."""
    axis = (b - a).unsqueeze(1)  # (B, 1, S, 3)
    offset = points.unsqueeze(2) - a.unsqueeze(1)  # (B, P, S, 3)
    length2 = (axis * axis).sum(-1).clamp(min=1e-12)
    s = ((offset * axis).sum(-1) / length2).clamp(0.0, 1.0)
    return (offset - s.unsqueeze(-1) * axis).norm(dim=-1)
