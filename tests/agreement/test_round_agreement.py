"""The fast backend against pybullet among cylinders and spheres: random configurations, motions, shapes at
the limits, and how deep a round obstacle cuts into the robot's base. The hand-built contacts (touching,
1 mm apart, 1 mm inside; a cylinder's side, flat face, rim, a rotated cylinder, a sphere) are cases of
kgp.agreement.cases, run by test_agreement.py."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.agreement import BAND, compare
from kgp.collision import interpolate
from kgp.errors import WorkspaceError
from kgp.world.workspace import Cylinder, Sphere, Workspace
from round_workspace import round_workspace

SAMPLE = 4000


@pytest.fixture
def pair(make_checker):
    def factory(workspace):
        return make_checker(workspace), make_checker(workspace, backend="pybullet")

    return factory


def test_every_difference_among_cylinders_and_spheres_is_explained(pair):
    fast, bullet = pair(round_workspace())
    qs = fast.robot.sample(np.random.default_rng(21), SAMPLE)
    result = compare(fast, bullet, qs)
    assert result.outside == 0, [(d.kind, d.exact, d.rounded, d.q.tolist()) for d in result.differences]
    assert result.differing <= SAMPLE // 200
    assert all(d.kind != "surface" or abs(d.exact) < BAND for d in result.differences)
    # the shapes are really in the way: a fair share of the states touch a cylinder or a sphere
    touched = {other for q in qs[~fast.is_valid_batch(qs)][:300] for _, other, _ in fast.contacts(q)}
    assert {"pipe", "bar", "drum", "ball", "knob"} <= touched


def test_motions_among_cylinders_and_spheres_agree(pair, rng):
    fast, bullet = pair(round_workspace())
    qs = fast.robot.sample(rng, 600)
    free = qs[fast.is_valid_batch(qs)][:50]
    a, b = free[:-1], free[1:]
    ok_fast, ok_bullet = fast.is_motion_valid_batch(a, b), bullet.is_motion_valid_batch(a, b)
    for i in np.flatnonzero(ok_fast != ok_bullet):
        assert compare(fast, bullet, interpolate(a[i], b[i], fast.resolution)).outside == 0
    assert 0 < ok_fast.sum() < len(a)


@pytest.mark.parametrize("backend", ["fast", "pybullet"])
def test_round_shapes_at_the_size_limits_are_never_dropped(backend, make_checker):
    """A 100 m sphere whose surface stands 0.3 m from the base blocks the arm reaching past it; a 1 mm
    cylinder blocks the flange it sits on."""
    from kgp.robot import UR5E

    towards, away = np.array([np.pi, -0.3, 0.0, 0.0, 0.0, 0.0]), np.array([0.0, -0.3, 0.0, 0.0, 0.0, 0.0])
    huge = make_checker(Workspace("huge", obstacles=(Sphere("planet", (50.3, 0.0, 0.0), 50.0),), robot="ur5e"), backend=backend)
    assert not huge.is_valid(towards) and huge.is_valid(away)
    flange = UR5E.tool_positions(away)
    tiny = make_checker(Workspace("tiny", obstacles=(Cylinder("pin", tuple(flange), 0.001, 0.001, (0.4, 0.2, 0.0)),), robot="ur5e"), backend=backend)
    assert not tiny.is_valid(away)


@pytest.mark.parametrize("backend", ["fast", "pybullet"])
def test_a_round_obstacle_may_rest_on_the_base_but_not_cut_into_it(backend, make_checker):
    """The UR5e's base housing is a cylinder up to 0.09 m (src/kgp/assets/ur5e.urdf); a sphere resting on
    its top is accepted, one sunk into its side is refused with one line naming it."""
    resting = Workspace("rest", obstacles=(Sphere("ball", (0.0, 0.0, 0.09 + 0.05 + 1e-4), 0.05),), robot="ur5e")
    make_checker(resting, backend=backend)
    sunk = Workspace("sunk", obstacles=(Sphere("ball", (0.12, 0.0, 0.1), 0.05),), robot="ur5e")
    with pytest.raises(WorkspaceError, match="ball") as info:
        make_checker(sunk, backend=backend)
    assert "\n" not in str(info.value)
