"""What each link of the arm has near it: the ``near`` channels of the ``rich-near`` features (torch, no gradients).

The paper's graph never lets an obstacle node see the arm: an obstacle's embedding depends on its corners alone
and reaches a joint node as one sum over every corner of the scene (:meth:`kgp.model.KGNet.propagate_grouped`).
In one cell the sum names the cell; among a shelf's boards or a cage's bars it has to tell the network which of
20 obstacles is the one a link is about to touch, and it cannot. The ``rich-near`` features give each current- and
goal-joint node what the robot's geometry knows about its own link at that configuration (knowledge, not a learned
guess), computed from the same obstacle corners the graph holds:

* channel 0, ``w``: the link's proximity, ``clamp(1 - c / NEAR_RANGE, 0, 1.5)``, ``c`` the least clearance [m] of
  the link's collision spheres (:mod:`kgp.learning.clearance`) to any obstacle (negative inside one): 0 beyond
  :data:`NEAR_RANGE`, 1 at contact;
* channels 1-3: ``w`` times the unit vector (world frame) along which that clearance grows fastest at the nearest
  sphere (away from the obstacle);
* channel 4: the joint's escape rate, ``sum_l w_l u_l . (z_i x (p_l - o_i))`` over the links ``l`` joint ``i``
  moves: how fast turning joint ``i`` (axis ``z_i`` through ``o_i``) moves the nearest spheres ``p_l`` away
  from their obstacles [m/rad], weighted by their proximity.

Obstacles are read as the oriented boxes their 8 corners span (a cylinder or ball as its bounding box, as the
graph's corners stand for it: :data:`kgp.world.obstacles.ROUND_CORNERS`), so training and planning see the same
geometry from the same input. Padded obstacle slots (``mask`` False) are far away.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from numba import njit

from kgp.learning.clearance import chain_frames, sphere_model
from kgp.learning.graph import JOINTS

#: Clearance [m] beyond which a link's proximity is 0.
NEAR_RANGE = 0.3
#: Channels the ``near`` part adds to a joint or goal node.
NEAR_CHANNELS = 5
#: Largest proximity (a sphere deep inside an obstacle).
_MOST = 1.5


def boxes_from_corners(corners: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(centre (..., K, 3), rotation (..., K, 3, 3) box to world, half extents (..., K, 3)) of the boxes whose
    corners (..., K, 8, 3) are in :meth:`kgp.world.obstacles.Box.corners`' order (x slowest, z fastest)."""
    centre = corners.mean(dim=-2)
    axes = torch.stack([corners[..., 4, :] - corners[..., 0, :], corners[..., 2, :] - corners[..., 0, :],
                        corners[..., 1, :] - corners[..., 0, :]], dim=-1) / 2  # columns: half axes
    half = axes.norm(dim=-2)
    rotation = axes / half.clamp(min=1e-9).unsqueeze(-2)
    return centre, rotation, half


def near_features(q: torch.Tensor, corners: torch.Tensor, mask: torch.Tensor, base: torch.Tensor | None = None, *,
                  robot: str) -> torch.Tensor:
    """The near channels of each joint node at configurations ``q``, (B, 6, :data:`NEAR_CHANNELS`).

    Shapes: q (B, 6) [rad]; corners (B, K, 8, 3) [m] (world frame); mask (B, K) bool (present obstacles);
    base (B, 3) or (3,) [m] or None (the origin).
    """
    batch = q.shape[0]
    out = q.new_zeros(batch, JOINTS, NEAR_CHANNELS)
    if corners.shape[1] == 0 or batch == 0:
        return out
    spheres = sphere_model(robot)
    frames = chain_frames(q, base, robot=spheres)  # (B, 8, 4, 4)
    links = torch.as_tensor(spheres.links, device=q.device)
    local = torch.as_tensor(spheres.centres, dtype=q.dtype, device=q.device)
    placed = frames[:, links]
    points = (placed[..., :3, :3] @ local.unsqueeze(-1)).squeeze(-1) + placed[..., :3, 3]  # (B, P, 3)
    radii = torch.as_tensor(spheres.radii, dtype=q.dtype, device=q.device)
    centre, rotation, half = boxes_from_corners(corners.to(q.dtype))
    # each sphere's clearance to each obstacle, (B, P, K), then its nearest obstacle
    box_local = torch.einsum("bpki,bkij->bpkj", points.unsqueeze(2) - centre.unsqueeze(1), rotation)
    excess = box_local.abs_().sub_(half.unsqueeze(1))
    clearance = excess.clamp(min=0.0).norm(dim=-1).add_(excess.max(dim=-1).values.clamp_(max=0.0)).sub_(radii[None, :, None])
    clearance = clearance.masked_fill_(~mask.unsqueeze(1), float("inf"))
    nearest, which = clearance.min(dim=-1)  # (B, P)
    # the direction of steepest clearance growth, for the nearest obstacle only
    pick = which.unsqueeze(-1)
    c = centre.gather(1, pick.expand(-1, -1, 3))  # (B, P, 3)
    r = rotation.gather(1, pick.unsqueeze(-1).expand(-1, -1, 3, 3))  # (B, P, 3, 3)
    h = half.gather(1, pick.expand(-1, -1, 3))
    local = ((points - c).unsqueeze(-2) @ r).squeeze(-2)
    sign = torch.where(local < 0, -1.0, 1.0).to(q.dtype)
    gap = local.abs() - h
    outside = gap.clamp(min=0.0)
    out_norm = outside.norm(dim=-1, keepdim=True)
    inward = torch.nn.functional.one_hot(gap.argmax(dim=-1), 3).to(q.dtype)
    direction = torch.where(out_norm > 0, outside / out_norm.clamp(min=1e-12), inward) * sign
    away = (r @ direction.unsqueeze(-1)).squeeze(-1)  # (B, P, 3) world
    node = (links - 1).clamp(min=0, max=JOINTS - 1)
    member = node.unsqueeze(0) == torch.arange(JOINTS, device=q.device).unsqueeze(1)  # (6, P)
    per_node = torch.where(member.unsqueeze(0), nearest.unsqueeze(1), torch.full_like(nearest.unsqueeze(1), float("inf")))
    closest, sphere = per_node.min(dim=-1)  # (B, 6)
    weight = (1.0 - closest / NEAR_RANGE).clamp(min=0.0, max=_MOST)
    weight = torch.where(torch.isfinite(closest), weight, torch.zeros_like(weight))
    u = away.gather(1, sphere.unsqueeze(-1).expand(-1, -1, 3))  # (B, 6, 3)
    p = points.gather(1, sphere.unsqueeze(-1).expand(-1, -1, 3))
    axis, origin = frames[:, 1 : JOINTS + 1, :3, 2], frames[:, 1 : JOINTS + 1, :3, 3]  # joint i: frame i + 1
    lever = torch.linalg.cross(axis.unsqueeze(2).expand(-1, -1, JOINTS, -1), p.unsqueeze(1) - origin.unsqueeze(2))
    rate = (lever * u.unsqueeze(1)).sum(dim=-1)  # (B, joint i, link l)
    moves = torch.triu(torch.ones(JOINTS, JOINTS, dtype=torch.bool, device=q.device))  # joint i moves links l >= i
    out[..., 0] = weight
    out[..., 1:4] = weight.unsqueeze(-1) * u
    out[..., 4] = (rate * weight.unsqueeze(1) * moves).sum(dim=-1)
    return out


def planning_arrays(corners, mask, base, robot: str) -> tuple:
    """What :func:`near_kernel` takes after the configurations, for one workspace (numpy, float64): the
    robot's chain and spheres, the obstacles as boxes."""
    spheres = sphere_model(robot)
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 8, 3)
    present = np.ones(len(corners), dtype=bool) if mask is None else np.asarray(mask, dtype=bool).reshape(-1)
    centre, rotation, half = (t.numpy() for t in boxes_from_corners(torch.from_numpy(corners[present])))
    root = np.eye(4)
    root[:3, 3] = 0.0 if base is None else np.asarray(base, dtype=np.float64)
    if spheres.root is not None:
        root = root @ spheres.root
    return (root, np.ascontiguousarray(spheres.fixed, dtype=np.float64), np.asarray(spheres.links, dtype=np.int64),
            np.ascontiguousarray(spheres.centres, dtype=np.float64), np.asarray(spheres.radii, dtype=np.float64),
            np.ascontiguousarray(centre), np.ascontiguousarray(rotation), np.ascontiguousarray(half))


@njit(cache=True)
def near_kernel(q, root, fixed, links, local, radii, centre, rotation, half):
    """:func:`near_features` for configurations q (B, 6) [rad] in one workspace, compiled (float64): (B, 6, 5)."""
    batch, count, boxes = q.shape[0], links.shape[0], centre.shape[0]
    out = np.zeros((batch, JOINTS, NEAR_CHANNELS))
    frames = np.empty((JOINTS + 2, 4, 4))
    rz = np.eye(4)
    for b in range(batch):
        frames[0] = root
        current = root.copy()
        for i in range(JOINTS):
            c, s = math.cos(q[b, i]), math.sin(q[b, i])
            rz[0, 0], rz[0, 1], rz[1, 0], rz[1, 1] = c, -s, s, c
            current = _product(current, rz)
            frames[i + 1] = current
            current = _product(current, fixed[i])
        frames[JOINTS + 1] = current
        best = np.full(JOINTS, np.inf)
        point = np.zeros((JOINTS, 3))
        away = np.zeros((JOINTS, 3))
        world = np.empty(3)
        box = np.empty(3)
        gap = np.empty(3)
        for p in range(count):
            f = links[p]
            for j in range(3):
                world[j] = (frames[f, j, 0] * local[p, 0] + frames[f, j, 1] * local[p, 1] + frames[f, j, 2] * local[p, 2]
                            + frames[f, j, 3])
            node = min(max(f - 1, 0), JOINTS - 1)
            for k in range(boxes):
                outside, most, axis = 0.0, -np.inf, 0
                for j in range(3):  # R^T (x - c), then how far out of the slab
                    box[j] = ((world[0] - centre[k, 0]) * rotation[k, 0, j] + (world[1] - centre[k, 1]) * rotation[k, 1, j]
                              + (world[2] - centre[k, 2]) * rotation[k, 2, j])
                    gap[j] = abs(box[j]) - half[k, j]
                    if gap[j] > 0.0:
                        outside += gap[j] * gap[j]
                    if gap[j] > most:
                        most, axis = gap[j], j
                outside = math.sqrt(outside)
                clearance = outside + min(most, 0.0) - radii[p]
                if clearance < best[node]:
                    best[node] = clearance
                    for j in range(3):
                        point[node, j] = world[j]
                    for i in range(3):  # away = R d, d the box-frame direction of steepest growth
                        away[node, i] = 0.0
                    for j in range(3):
                        if outside > 0.0:
                            d = max(gap[j], 0.0) / outside
                        else:
                            d = 1.0 if j == axis else 0.0
                        if box[j] < 0.0:
                            d = -d
                        for i in range(3):
                            away[node, i] += rotation[k, i, j] * d
        for node in range(JOINTS):
            if best[node] == np.inf:
                continue
            weight = min(max(1.0 - best[node] / NEAR_RANGE, 0.0), _MOST)
            out[b, node, 0] = weight
            for j in range(3):
                out[b, node, 1 + j] = weight * away[node, j]
        for i in range(JOINTS):  # joint i's escape rate over the links it moves
            ax, ay, az = frames[i + 1, 0, 2], frames[i + 1, 1, 2], frames[i + 1, 2, 2]
            total = 0.0
            for node in range(i, JOINTS):
                weight = out[b, node, 0]
                if weight > 0.0:
                    rx, ry, rz_ = (point[node, 0] - frames[i + 1, 0, 3], point[node, 1] - frames[i + 1, 1, 3],
                                   point[node, 2] - frames[i + 1, 2, 3])
                    lever = (ay * rz_ - az * ry, az * rx - ax * rz_, ax * ry - ay * rx)
                    total += weight * (lever[0] * away[node, 0] + lever[1] * away[node, 1] + lever[2] * away[node, 2])
            out[b, i, 4] = total
    return out


@njit(cache=True)
def _product(a, b):
    """a @ b of two (4, 4) transforms, without BLAS."""
    out = np.empty((4, 4))
    for i in range(4):
        for j in range(4):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j] + a[i, 3] * b[3, j]
    return out
