"""The fast backend against pybullet: random configurations in every shipped workspace and the dynamic
cell, hand-built contacts, motions, planners' paths. Every difference must be explained (within 0.1 mm
of a surface, pybullet's 1 mm margin, or pybullet's history); ``tools/check_agreement.py`` runs the
large sample (docs/collision.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kgp.agreement import BAND, compare
from kgp.agreement.cases import contact_cases
from kgp.collision import interpolate
from kgp.human import read_motion_csv
from kgp.world.workspace import Box, Workspace, load_workspace

SHIPPED = Path(__file__).resolve().parents[2] / "src" / "kgp" / "assets" / "workspaces"
STATIC = sorted(SHIPPED.glob("train/*.yaml")) + sorted(SHIPPED.glob("unseen/*.yaml"))
#: Configurations per workspace here (the tool's default is 100,000).
SAMPLE = 3000


@pytest.fixture
def pair(make_checker):
    def factory(workspace):
        return make_checker(workspace), make_checker(workspace, backend="pybullet")

    return factory


@pytest.mark.parametrize("path", STATIC, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_difference_is_explained(path, pair):
    fast, bullet = pair(load_workspace(path))
    result = compare(fast, bullet, fast.robot.sample(np.random.default_rng(abs(hash(path.stem)) % 2**32), SAMPLE))
    assert result.outside == 0, [(d.kind, d.exact, d.rounded, d.q.tolist()) for d in result.differences]
    assert result.differing <= SAMPLE // 200  # a handful, all at a surface
    assert all(d.kind != "surface" or abs(d.exact) < BAND for d in result.differences)


def test_the_dynamic_cell_with_the_workers_arm_at_poses_of_its_motion(pair):
    workspace = load_workspace(SHIPPED / "dynamic" / "ws01-worker.yaml")
    motion = read_motion_csv(workspace.human.motion)
    fast, bullet = pair(workspace)
    rng = np.random.default_rng(5)
    blocked_by_arm = 0
    for t in np.linspace(motion.start, motion.end, 6):
        armed_fast, armed_bullet = fast.with_human(motion.at(t)), bullet.with_human(motion.at(t))
        qs = fast.robot.sample(rng, 500)
        result = compare(armed_fast, armed_bullet, qs)
        assert result.outside == 0
        blocked_by_arm += sum(any(other.startswith("human:") for _, other, _ in armed_fast.contacts(q)) for q in qs[:100])
    assert blocked_by_arm > 0  # the arm is really in the way somewhere


@pytest.mark.parametrize("case", contact_cases(), ids=lambda c: c.name)
def test_hand_built_contacts(case, pair):
    fast, bullet = pair(case.workspace)
    fast, bullet = fast.with_human(case.human), bullet.with_human(case.human)
    result = compare(fast, bullet, case.q[None])
    if case.gap != 0.0:  # 1 mm from the surface: both must give the geometric answer
        assert fast.is_valid(case.q) is bullet.is_valid(case.q) is (case.gap > 0)
    else:
        assert result.outside == 0


def test_motions_agree_and_count_the_same_states(pair, rng):
    fast, bullet = pair(load_workspace(SHIPPED / "train" / "ws03.yaml"))
    qs = fast.robot.sample(rng, 400)
    free = qs[fast.is_valid_batch(qs)][:60]
    a, b = free[:-1], free[1:]
    ok_fast, ok_bullet = fast.is_motion_valid_batch(a, b), bullet.is_motion_valid_batch(a, b)
    for i in np.flatnonzero(ok_fast != ok_bullet):  # differences only where some state of the motion is one
        assert compare(fast, bullet, interpolate(a[i], b[i], fast.resolution)).outside == 0
    same = ok_fast == ok_bullet
    before_fast, before_bullet = fast.checks, bullet.checks
    singles = [fast.is_motion_valid(x, y) for x, y in zip(a[same], b[same])]
    [bullet.is_motion_valid(x, y) for x, y in zip(a[same], b[same])]
    assert singles == ok_fast[same].tolist()
    assert fast.checks - before_fast == bullet.checks - before_bullet  # same states, same order, same early exit


@pytest.mark.parametrize("backend", ["fast", "pybullet"])
def test_a_huge_box_is_never_dropped(backend, make_checker):
    """A 100 m box (the largest a workspace allows) whose face stands 0.3 m from the base blocks the arm
    reaching past it, and a 1 mm cube blocks the flange it sits on."""
    wall = make_checker(Workspace("wall", obstacles=(Box("wall", (50.3, 0.0, 0.0), (100.0, 100.0, 100.0)),), robot="ur5e"), backend=backend)
    towards, away = np.array([np.pi, -0.3, 0.0, 0.0, 0.0, 0.0]), np.array([0.0, -0.3, 0.0, 0.0, 0.0, 0.0])
    assert not wall.is_valid(towards) and wall.is_valid(away)
    assert not wall.is_motion_valid(away, towards)
    from kgp.robot import UR5E

    flange = UR5E.tool_positions(away)
    tiny = make_checker(Workspace("tiny", obstacles=(Box("grain", tuple(flange), (0.001, 0.001, 0.001)),), robot="ur5e"), backend=backend)
    assert not tiny.is_valid(away)


@pytest.mark.parametrize("name", ["rrtconnect", "kg-hybrid"])
def test_paths_the_fast_backend_validates_are_valid_under_pybullet(name, pair):
    from kgp.planner.models import resolve_model
    from kgp.planner.queries import random_query
    from kgp.planner.registry import make_planner, needs_model

    fast, bullet = pair(load_workspace(SHIPPED / "train" / "ws02.yaml"))
    planner = make_planner(name, model=resolve_model(None, "ur5e") if needs_model(name) else None)
    rng = np.random.default_rng(11)
    solved = 0
    for seed in range(4):
        start, goal = random_query(fast, rng)
        result = planner.plan(fast, start, goal, time_limit=2.0, seed=seed)
        if result.success:
            solved += 1
            assert fast.is_path_valid(result.waypoints)
            assert bullet.is_path_valid(result.waypoints)
    assert solved >= 2
