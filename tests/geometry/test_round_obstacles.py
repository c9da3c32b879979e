"""Cylinder and sphere obstacles in the fast checker: exact signed distances against brute force (seeded random
configurations), free() against those distances, and certified motions that stay sound among them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kgp.collision import interpolate
from kgp.geometry import Scene, read_urdf
from kgp.geometry.primitives import segment_point_sq
from kgp.robot import UR5E
from kgp.world.workspace import Cylinder, Sphere, Workspace
from round_workspace import round_workspace

SAMPLES = np.linspace(0.0, 1.0, 20001)


def test_segment_point_distance_is_the_minimum_over_the_segment(rng):
    for _ in range(300):
        a, b, point = rng.uniform(-0.5, 0.5, (3, 3))
        if rng.random() < 0.1:
            b = a.copy()  # a point, not a segment
        exact = segment_point_sq(a, b, point)
        dense = float(np.min(np.sum((a + SAMPLES[:, None] * (b - a) - point) ** 2, axis=1)))
        assert exact <= dense + 1e-15
        assert math.sqrt(dense) - math.sqrt(exact) <= np.linalg.norm(b - a) / (len(SAMPLES) - 1) + 1e-12


def _signed(points: np.ndarray, obstacle) -> np.ndarray:
    """Exact signed distance [m] of each point (N, 3) to the solid obstacle (< 0 inside: minus the depth)."""
    if isinstance(obstacle, Sphere):
        return np.linalg.norm(points - obstacle.center, axis=1) - obstacle.radius
    local = (points - np.asarray(obstacle.center)) @ obstacle.rotation
    ez = np.abs(local[:, 2]) - obstacle.length / 2
    er = np.hypot(local[:, 0], local[:, 1]) - obstacle.radius
    outside = np.hypot(np.maximum(ez, 0.0), np.maximum(er, 0.0))
    return np.where((ez > 0) | (er > 0), outside, np.maximum(ez, er))


def test_capsule_distances_to_cylinders_and_spheres_are_the_minimum_over_the_segment():
    """``min_t sd(p(t)) - r``: exact where apart (to the search's tolerance), the deepest point where inside."""
    rng = np.random.default_rng(0)
    workspace = round_workspace()
    model = read_urdf(UR5E.urdf_path)
    scene = Scene(model, workspace.base, workspace.obstacles)
    round_obstacles = {o.name: o for o in workspace.obstacles if o.shape != "box"}
    compared = inside = 0
    for q in UR5E.sample(rng, 40):
        segments = scene.segments(q)
        reported: dict = {}
        for contact in scene.contacts(q, within=np.inf):
            if contact.kind in ("cylinder", "sphere"):
                reported.setdefault((contact.link, contact.other), []).append(contact.distance)
        for c, capsule in enumerate(model.capsules):
            if capsule.link == 0:
                continue  # the root's capsules never move: they are not tested against obstacles, as with boxes
            a, b = segments[c]
            step = np.linalg.norm(b - a) / (len(SAMPLES) - 1)
            for name, obstacle in round_obstacles.items():
                dense = float(np.min(_signed(a + SAMPLES[:, None] * (b - a), obstacle))) - capsule.radius
                values = reported[(model.links[capsule.link], name)]
                # one of the link's capsules is this one: its value is the dense minimum to the sampling step
                assert any(value <= dense + 1e-9 and dense - value <= step + 1e-9 for value in values)
                compared += 1
                inside += dense < -capsule.radius
    assert compared > 0 and inside > 0  # some segments enter a shape: the deepest-point branch is tested too


def test_free_is_every_signed_distance_above_zero(rng):
    workspace = round_workspace()
    scene = Scene(read_urdf(UR5E.urdf_path), workspace.base, workspace.obstacles)
    qs = UR5E.sample(rng, 3000)
    free = scene.free(qs)
    assert 0.05 < free.mean() < 0.95
    clearance = np.array([scene.clearance(q) for q in qs])
    np.testing.assert_array_equal(free, clearance > 0)


def test_a_sphere_and_a_cylinder_cut_by_a_capsule_are_reported_by_name():
    model = read_urdf(UR5E.urdf_path)
    upright = np.array([0.0, -np.pi / 2, 0.0, 0.0, 0.0, 0.0])
    segments = Scene(model, (0, 0, 0)).segments(upright)
    forearm = [k for k, c in enumerate(model.capsules) if model.links[c.link] == "forearm_link"][0]
    middle = segments[forearm].mean(axis=0)
    radius = model.capsules[forearm].radius
    for obstacle in (Sphere("ball", tuple(middle + [radius + 0.05 - 0.001, 0, 0]), 0.05),
                     Cylinder("post", tuple(middle + [radius + 0.05 - 0.001, 0, 0]), 0.05, 0.2, (0.0, 0.0, 0.3))):
        scene = Scene(model, (0, 0, 0), [obstacle])
        hit = [c for c in scene.contacts(upright) if c.other == obstacle.name]
        assert hit and hit[0].kind == obstacle.shape and hit[0].link == "forearm_link"
        assert hit[0].distance == pytest.approx(-0.001, abs=1e-9)
        assert not scene.free(upright[None])[0]


def test_no_certified_motion_among_cylinders_and_spheres_has_a_state_in_collision(make_checker, rng):
    checker = make_checker(round_workspace(), motion_check="certified")
    scene = checker._backend.scene  # its exact check of the dense states
    qs = checker.robot.sample(rng, 800)
    free = qs[checker.is_valid_batch(qs)]
    a = np.concatenate([free[:15], free[15:30]])
    b = np.concatenate([np.clip(free[:15] + rng.uniform(-0.4, 0.4, (15, 6)), -np.pi, np.pi), free[30:45]])
    passed = checker.is_motion_valid_batch(a, b)
    assert passed.any()
    for i in np.flatnonzero(passed):
        assert scene.free(interpolate(a[i], b[i], 1e-4)).all()


def test_a_lone_sphere_is_a_ball_whatever_the_approach(rng):
    """Against a sphere only the distance to its centre matters: a capsule end placed at a known distance
    from the centre in a random direction gives that distance less both radii."""
    model = read_urdf(UR5E.urdf_path)
    q = np.zeros(6)
    ends = Scene(model, (0, 0, 0)).segments(q)
    tool = len(model.capsules) - 1
    a, b = ends[tool]
    axis = (b - a) / np.linalg.norm(b - a)
    for _ in range(20):
        direction = rng.normal(size=3)
        direction -= min(0.0, direction @ axis) * axis  # away from the segment, beyond its end b
        direction /= np.linalg.norm(direction)
        if direction @ axis < 0.2:
            continue
        gap = rng.uniform(0.001, 0.2)
        sphere = Sphere("s", tuple(b + direction * (model.capsules[tool].radius + 0.03 + gap)), 0.03)
        scene = Scene(model, (0, 0, 0), Workspace("w", obstacles=(sphere,), robot="ur5e").obstacles)
        found = [c for c in scene.contacts(q, within=np.inf) if c.other == "s" and c.link == model.links[model.capsules[tool].link]]
        assert found[0].distance == pytest.approx(gap, abs=1e-12)
