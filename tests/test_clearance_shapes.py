"""The clearance penalty among cylinders and spheres: torch signed distances against the fast checker's exact
ones (seeded random points), no penalty with a margin meaning no contact, and a gradient that pushes out."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.geometry import kernels
from kgp.geometry.scene import pack_round
from kgp.learning.clearance import penetration
from kgp.learning.distances import box_arrays, obstacle_arrays, obstacle_signed_distance
from kgp.world.workspace import Cylinder, Sphere
from round_workspace import round_workspace


def _fast_signed(points: np.ndarray, obstacle) -> np.ndarray:
    """The fast checker's signed distance of each point (a capsule of no length and no radius) to ``obstacle``."""
    table = pack_round([obstacle])
    out = np.empty(len(points))
    for i, point in enumerate(points):
        ends = np.zeros((1, 4, 3))
        ends[0, :] = point
        sq = kernels.round_sq(ends, 0, table, 0, -1.0)
        out[i] = np.sqrt(sq) if sq > 0 else kernels.round_depth(ends, 0, table, 0)
    return out


def test_signed_distances_to_cylinders_and_spheres_equal_the_checkers(rng):
    signs = set()
    for _ in range(20):
        centre = tuple(rng.uniform(-0.5, 0.5, 3))
        obstacles = [Cylinder("c", centre, float(rng.uniform(0.02, 0.3)), float(rng.uniform(0.02, 0.6)), tuple(rng.uniform(-3, 3, 3))),
                     Sphere("s", centre, float(rng.uniform(0.02, 0.3)))]
        from kgp.world.workspace import Workspace

        arrays = obstacle_arrays([Workspace("w", obstacles=tuple(obstacles), base=(5.0, 5.0, 0.0), robot="ur5e")])
        base, centre_t, rotation, half, mask, kind = (torch.as_tensor(a) for a in arrays)
        reach = max(obstacles[0].radius, obstacles[0].length / 2, obstacles[1].radius)
        points = np.asarray(centre) + rng.uniform(-1.5 * reach, 1.5 * reach, (400, 3))
        ours = obstacle_signed_distance(torch.tensor(points)[None], centre_t, rotation, half, kind)[0].numpy()
        for k, obstacle in enumerate(obstacles):
            np.testing.assert_allclose(ours[:, k], _fast_signed(points, obstacle), atol=1e-12)
            signs.update((obstacle.shape, bool(v)) for v in ours[:, k] < 0)
    assert len(signs) == 4  # inside and outside of both shapes


def test_boxes_alone_give_the_box_arrays_and_round_shapes_are_refused_there():
    workspace = round_workspace()
    with pytest.raises(InputError, match="obstacle 'pipe' is a cylinder"):
        box_arrays([workspace])
    from kgp.world.workspace import Workspace

    boxes = Workspace("b", obstacles=tuple(o for o in workspace.obstacles if o.shape == "box"), robot="ur5e")
    for a, b in zip(box_arrays([boxes]), obstacle_arrays([boxes])):
        np.testing.assert_array_equal(a, b)


def _penalties(workspace, q, margin):
    arrays = [torch.as_tensor(a) for a in obstacle_arrays([workspace])]
    base, centre, rotation, half, mask, kind = (a.expand(len(q), *a.shape[1:]) for a in arrays)
    return penetration(q, base, centre, rotation, half, mask, margin=margin, kind=kind, robot="ur5e")


def test_no_penalty_with_a_5_mm_margin_means_no_contact_with_a_cylinder_or_sphere(rng):
    """Where the spheres keep 5 mm off every obstacle the checker finds no robot-obstacle contact; a positive
    penalty without margin is (almost) always a contact."""
    workspace = round_workspace()
    q = torch.tensor(rng.uniform(-np.pi, np.pi, (600, 6)))
    clear5 = _penalties(workspace, q, 0.005).numpy() == 0
    touching = _penalties(workspace, q, 0.0).numpy() > 0
    names = {o.name for o in workspace.obstacles}
    round_names = {o.name for o in workspace.obstacles if o.shape != "box"}
    with CollisionChecker(workspace) as checker:
        hit = [{other for _, other, _ in checker.contacts(x)} & names for x in q.numpy()]
    contact = np.array([bool(h) for h in hit])
    assert sum(bool(h & round_names) for h in hit) > 50  # the round shapes are really hit
    assert contact.any() and clear5.any()
    assert not np.any(clear5 & contact)
    assert np.mean(contact[touching]) > 0.98


def test_the_penalty_has_a_gradient_that_pushes_out_of_cylinders_and_spheres(rng):
    workspace = round_workspace()
    only_round = type(workspace)("r", obstacles=tuple(o for o in workspace.obstacles if o.shape != "box"), robot=workspace.robot)
    q = torch.tensor(rng.uniform(-np.pi, np.pi, (300, 6)), requires_grad=True)
    value = _penalties(only_round, q, 0.02)
    inside = value > 0
    assert inside.sum() > 20
    value.sum().backward()
    assert torch.isfinite(q.grad).all()
    direction = q.grad / q.grad.norm(dim=1, keepdim=True).clamp(min=1e-12)
    after = _penalties(only_round, (q - 1e-3 * direction).detach(), 0.02)
    assert torch.all(after[inside] < value[inside].detach())
