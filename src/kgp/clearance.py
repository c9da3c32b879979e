"""A differentiable clearance penalty: how far the robot's capsules reach into the obstacles (torch).

Training with it (``kgp train --clearance W``) adds to the paper's imitation
loss ``W`` times, per predicted configuration, the sum over the robot's
collision spheres and the workspace's obstacles of ``relu(r + margin - d)^2``
[m^2], ``d`` the signed distance from a sphere's centre to a box, a solid
cylinder or a ball (:func:`obstacle_signed_distance`), ``r`` its radius; with the worker's arm in the data (``/problems/human``), its three
capsules count as well (distance from a sphere's centre to a capsule's axis,
less the capsule's radius). The oracle's paths graze obstacles (median smallest clearance 10 mm
on the test split, a quarter under 2 mm), so a prediction a few hundredths
of a radian off lands in a box; the penalty pulls predictions away from
boxes where imitation alone cannot tell a side (docs/model.md measures it).

Each capsule of :data:`kgp.robot.CAPSULES` is covered by spheres of its
radius centred along its axis, at most half a radius apart: their union lies
inside the capsule and misses at most 3.2% of its radius (1.9 mm on the
upper arm) between two spheres. Self-collision is not part of the penalty;
the checker still decides what is feasible.

Forward kinematics is :func:`kgp.robot.link_frames` written in torch (tested
equal to it).
"""

from __future__ import annotations

import math

import numpy as np
import torch

from kgp.errors import InputError
from kgp.robot import _FIXED, CAPSULES, LINK_NAMES

#: Largest distance between neighbouring spheres, as a fraction of the capsule radius.
SPACING = 0.5
#: Codes of :func:`obstacle_arrays`' ``kind``: the obstacle's shape.
BOX, CYLINDER, SPHERE = 0, 1, 2
_KINDS = {"box": BOX, "cylinder": CYLINDER, "sphere": SPHERE}


def _spheres() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(link index (P,), centre in the link frame (P, 3), radius (P,)) of every sphere."""
    links, centres, radii = [], [], []
    for capsule in CAPSULES:
        p0, p1 = np.asarray(capsule.p0), np.asarray(capsule.p1)
        count = max(1, math.ceil(np.linalg.norm(p1 - p0) / (SPACING * capsule.radius) - 1e-9))
        for s in np.linspace(0.0, 1.0, count + 1):
            links.append(LINK_NAMES.index(capsule.link))
            centres.append(p0 + s * (p1 - p0))
            radii.append(capsule.radius)
    return np.asarray(links), np.asarray(centres), np.asarray(radii)


_LINKS, _CENTRES, _RADII = _spheres()


def link_frames(q: torch.Tensor, base: torch.Tensor | None = None) -> torch.Tensor:
    """World poses of every URDF link, (B, 8, 4, 4), for configurations (B, 6) [rad]; base (B, 3) or (3,) [m]."""
    batch = q.shape[0]
    fixed = torch.as_tensor(_FIXED, dtype=q.dtype, device=q.device)
    current = torch.eye(4, dtype=q.dtype, device=q.device).expand(batch, 4, 4)
    if base is not None:
        offset = torch.zeros(batch, 4, 4, dtype=q.dtype, device=q.device)
        offset[:, :3, 3] = base.to(q).expand(batch, 3)
        current = current + offset
    frames = [current]
    c, s = torch.cos(q), torch.sin(q)
    zero, one = torch.zeros_like(c[:, 0]), torch.ones_like(c[:, 0])
    for i in range(6):
        rz = torch.stack([
            torch.stack([c[:, i], -s[:, i], zero, zero], dim=-1),
            torch.stack([s[:, i], c[:, i], zero, zero], dim=-1),
            torch.stack([zero, zero, one, zero], dim=-1),
            torch.stack([zero, zero, zero, one], dim=-1),
        ], dim=-2)
        current = current @ rz
        frames.append(current)
        current = current @ fixed[i]
    frames.append(current)
    return torch.stack(frames, dim=1)


def sphere_centres(q: torch.Tensor, base: torch.Tensor | None = None) -> torch.Tensor:
    """World centres [m] of the collision spheres, (B, P, 3)."""
    frames = link_frames(q, base)[:, torch.as_tensor(_LINKS)]  # (B, P, 4, 4)
    local = torch.as_tensor(_CENTRES, dtype=q.dtype, device=q.device)
    return (frames[..., :3, :3] @ local.unsqueeze(-1)).squeeze(-1) + frames[..., :3, 3]


def sphere_radii(dtype=torch.float32, device=None) -> torch.Tensor:
    """Radii [m] of the collision spheres, (P,)."""
    return torch.as_tensor(_RADII, dtype=dtype, device=device)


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


def penetration(q: torch.Tensor, base: torch.Tensor, centre: torch.Tensor, rotation: torch.Tensor, half: torch.Tensor,
                mask: torch.Tensor, margin: float = 0.02, kind: torch.Tensor | None = None) -> torch.Tensor:
    """The penalty per configuration, ``sum relu(r + margin - d)^2`` [m^2] over spheres and present obstacles, (B,).

    Shapes: q (B, 6) [rad], base (B, 3) [m]; obstacles as in :func:`obstacle_signed_distance` (``kind`` None:
    all boxes); mask (B, K) bool.
    """
    points = sphere_centres(q, base)
    distance = obstacle_signed_distance(points, centre, rotation, half, kind)  # (B, P, K)
    reach = sphere_radii(q.dtype, q.device)[None, :, None] + margin - distance
    return (reach.clamp(min=0.0) ** 2 * mask.unsqueeze(1).to(q.dtype)).sum(dim=(1, 2))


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
                                 "this clearance penalty takes boxes only (kgp.clearance.obstacle_arrays takes every shape)")
    return obstacle_arrays(workspaces)[:5]


def segment_distance(points: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Distance [m] from points (B, P, 3) to segments from ``a`` to ``b`` (B, S, 3); (B, P, S)."""
    axis = (b - a).unsqueeze(1)  # (B, 1, S, 3)
    offset = points.unsqueeze(2) - a.unsqueeze(1)  # (B, P, S, 3)
    length2 = (axis * axis).sum(-1).clamp(min=1e-12)
    s = ((offset * axis).sum(-1) / length2).clamp(0.0, 1.0)
    return (offset - s.unsqueeze(-1) * axis).norm(dim=-1)


def human_penetration(q: torch.Tensor, base: torch.Tensor, joints: torch.Tensor, radii: torch.Tensor,
                      margin: float = 0.02) -> torch.Tensor:
    """The penalty of the worker's arm, ``sum relu(r + r_arm + margin - d)^2`` [m^2] over spheres and arm capsules, (B,).

    Shapes: q (B, 6) [rad], base (B, 3) [m], joints (B, 4, 3) [m] (shoulder, elbow,
    wrist, hand tip), radii (3,) or (B, 3) [m] of upper arm, forearm, hand.
    """
    points = sphere_centres(q, base)
    distance = segment_distance(points, joints[:, :-1], joints[:, 1:])  # (B, P, 3)
    arm = radii.to(q)
    arm = arm.unsqueeze(-2) if arm.dim() == 2 else arm[None, None, :]  # (B, 1, 3) or (1, 1, 3)
    reach = sphere_radii(q.dtype, q.device)[None, :, None] + arm + margin - distance
    return (reach.clamp(min=0.0) ** 2).sum(dim=(1, 2))


def _self_pairs() -> tuple[np.ndarray, np.ndarray]:
    """Sphere index pairs (i, j), i < j, on links the checker tests against each other (not parent and child)."""
    i, j = np.triu_indices(len(_LINKS), k=1)
    keep = np.abs(_LINKS[i] - _LINKS[j]) >= 2
    return i[keep], j[keep]


_PAIR_I, _PAIR_J = _self_pairs()


def self_penetration(q: torch.Tensor, margin: float = 0.0) -> torch.Tensor:
    """Self-collision penalty ``sum relu(r_i + r_j + margin - |c_i - c_j|)^2`` [m^2] over sphere pairs of
    links that are not parent and child (the pairs the checker tests), (B,). The spheres lie inside the
    capsules, so with ``margin`` 0 the penalty is positive only where the checker's capsules overlap."""
    return self_penetration_of(sphere_centres(q), margin)


def self_penetration_of(centres: torch.Tensor, margin: float = 0.0) -> torch.Tensor:
    """:func:`self_penetration` from sphere centres (B, P, 3) [m] already computed (by
    :func:`sphere_centres`, any base), so one forward kinematics serves every term; (B,)."""
    i, j = torch.as_tensor(_PAIR_I), torch.as_tensor(_PAIR_J)
    distance = (centres[:, i] - centres[:, j]).norm(dim=-1)
    radii = sphere_radii(centres.dtype, centres.device)
    return ((radii[i] + radii[j] + margin - distance).clamp(min=0.0) ** 2).sum(dim=1)
