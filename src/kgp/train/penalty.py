"""The clearance penalty of a training batch, computed only where it can be non-zero.

:func:`kgp.learning.clearance.penetration` evaluates every collision sphere against every obstacle slot of a
padded workspace: (samples x spheres x obstacles) signed distances and their gradients, although in a
cell of 20 boards a sphere is within its reach of one or two. :class:`ObstaclePenalty` first bounds
each sphere-obstacle distance from below by the distance to the obstacle's bounding ball (no gradient),
then evaluates the exact signed distance only for the pairs that bound leaves within reach, and sums
``relu(r + margin - d)^2`` per sample. A pair that is skipped has ``d >= r + margin`` and contributes
exactly zero, value and gradient, so the sum equals the dense one up to rounding (tested).
"""

from __future__ import annotations

import torch

from kgp.learning.clearance import sphere_centres, sphere_radii
from kgp.learning.distances import BOX, CYLINDER, SPHERE, obstacle_signed_distance


def bounding_radii(half: torch.Tensor, kind: torch.Tensor) -> torch.Tensor:
    """Radius [m] of a ball about each obstacle's centre that holds the whole obstacle, (..., K).

    ``half`` and ``kind`` as :func:`kgp.learning.distances.obstacle_arrays` gives them: a box's half extents,
    a cylinder's (radius, radius, half length), a ball's radius three times."""
    box = half.norm(dim=-1)
    cylinder = torch.sqrt(half[..., 0] ** 2 + half[..., 2] ** 2)
    ball = half[..., 0]
    return torch.where(kind == SPHERE, ball, torch.where(kind == CYLINDER, cylinder, box))


class ObstaclePenalty:
    """The obstacle clearance penalty of configurations in indexed workspaces.

    Args:
        boxes: per workspace (base (W, 3), centre (W, K, 3), rotation (W, K, 3, 3), half (W, K, 3),
            mask (W, K) bool, kind (W, K) int) as tensors on one device.
        robot: whose collision spheres (:func:`kgp.learning.clearance.sphere_model`).
    """

    def __init__(self, boxes: tuple[torch.Tensor, ...], robot) -> None:
        self.base, self.centre, self.rotation, self.half, self.mask, kind = boxes
        self.kind = kind.to(torch.long) if kind is not None else torch.full_like(self.mask, BOX, dtype=torch.long)
        self.bound = bounding_radii(self.half, self.kind)
        self.robot = robot

    def __call__(self, q: torch.Tensor, workspace: torch.Tensor, margin: float) -> torch.Tensor:
        """``sum relu(r + margin - d)^2`` [m^2] over spheres and present obstacles of each configuration
        q (S, 6) [rad] in workspace ``workspace`` (S,) long, (S,)."""
        points = sphere_centres(q, self.base[workspace], robot=self.robot)  # (S, P, 3)
        radii = sphere_radii(q.dtype, q.device, robot=self.robot)  # (P,)
        total = q.new_zeros(len(q))
        if self.centre.shape[1] == 0 or len(q) == 0:
            return total
        with torch.no_grad():
            centre = self.centre[workspace]  # (S, K, 3)
            near = (points.unsqueeze(2) - centre.unsqueeze(1)).norm(dim=-1) - self.bound[workspace].unsqueeze(1)
            candidates = (near < radii[None, :, None] + margin) & self.mask[workspace].unsqueeze(1)
            s, p, k = candidates.nonzero(as_tuple=True)
        if len(s) == 0:
            return total
        w = workspace[s]
        distance = obstacle_signed_distance(points[s, p].unsqueeze(1), self.centre[w, k].unsqueeze(1),
                                            self.rotation[w, k].unsqueeze(1), self.half[w, k].unsqueeze(1),
                                            self.kind[w, k].unsqueeze(1))[:, 0, 0]
        reach = (radii[p] + margin - distance).clamp(min=0.0)
        return total.index_add(0, s, reach**2)
