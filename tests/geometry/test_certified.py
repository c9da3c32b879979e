"""Certified motions: what conservative advancement passes has no state in collision, even sampled at 1e-4 rad."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kgp.collision import CollisionChecker, interpolate
from kgp.errors import InputError
from kgp.world.workspace import Box, Workspace, load_workspace

SHIPPED = Path(__file__).resolve().parents[2] / "src" / "kgp" / "assets" / "workspaces"
WORKSPACES = sorted(SHIPPED.glob("train/*.yaml")) + sorted(SHIPPED.glob("unseen/*.yaml"))


@pytest.mark.parametrize("path", WORKSPACES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_no_certified_motion_has_a_state_inside_a_box_at_1e4_rad(path, make_checker):
    checker = make_checker(load_workspace(path), motion_check="certified")
    scene = checker._backend.scene  # its exact check of the dense states
    rng = np.random.default_rng(sum(map(ord, path.stem)))
    qs = checker.robot.sample(rng, 600)
    free = qs[checker.is_valid_batch(qs)]
    # short motions (most pass) and long ones (most do not)
    a = np.concatenate([free[:12], free[12:24]])
    b = np.concatenate([np.clip(free[:12] + rng.uniform(-0.4, 0.4, (12, 6)), -np.pi, np.pi), free[24:36]])
    passed = checker.is_motion_valid_batch(a, b)
    assert passed.any()
    for i in np.flatnonzero(passed):
        assert scene.free(interpolate(a[i], b[i], 1e-4)).all()


def test_certified_agrees_with_sampled_away_from_contact_and_is_never_less_strict(make_workspace, make_checker, rng):
    workspace = make_workspace(Box("post", (0.45, 0.0, 0.3), (0.1, 0.1, 0.6)))
    certified = make_checker(workspace, motion_check="certified")
    sampled = make_checker(workspace)
    qs = certified.robot.sample(rng, 400)
    free = qs[sampled.is_valid_batch(qs)][:41]
    a, b = free[:-1], free[1:]
    proved, seen = certified.is_motion_valid_batch(a, b), sampled.is_motion_valid_batch(a, b)
    assert not np.any(proved & ~seen)  # what sampling sees collide is never proved free
    assert proved.sum() >= 0.8 * seen.sum()
    assert [certified.is_motion_valid(x, y) for x, y in zip(a, b)] == proved.tolist()


def test_certified_needs_the_fast_backend():
    with pytest.raises(InputError, match="certified with the fast checker"):
        CollisionChecker(Workspace("empty", robot="ur5e"), backend="pybullet", motion_check="certified")
