"""rrtconnect-fast: the compiled RRTConnect answers as the checker does (seeded properties on real scenes)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.bench.protocol import make_rows
from kgp.collision import CollisionChecker, _bisection_order
from kgp.errors import InputError
from kgp.geometry.motions import order_into
from kgp.human import read_motion_csv
from kgp.planner import rrtconnect_kernel as kernel
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.planner.rrtconnect import FastRRTConnect, search
from kgp.planner.rrtconnect_bounds import levers as _levers
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace


@pytest.fixture(scope="module")
def cell():
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws04.yaml"))
    roadmap = Roadmap(checker, RoadmapConfig(nodes=400, seed=4))
    rng = np.random.default_rng(25)
    yield checker, [random_query(checker, rng, roadmap=roadmap) for _ in range(5)]
    checker.close()


@pytest.fixture(scope="module")
def worker():
    checker = CollisionChecker(load_workspace(SHIPPED / "dynamic" / "ws01-worker.yaml"))
    yield checker, read_motion_csv(checker.workspace.human.motion)
    checker.close()


def test_order_is_the_checkers():
    longest = 700
    order, lows, highs = (np.empty(2 * longest + 3, dtype=np.int64) for _ in range(3))
    for n in range(1, longest):
        order_into(n, order, lows, highs)  # the scratch the search hands it, reused across n
        np.testing.assert_array_equal(order[:n], _bisection_order(n))


def test_motions_answer_and_count_as_the_checker(cell):
    """Property (seeded): the kernel's motion test and ``is_motion_valid`` agree on every motion, counts included."""
    checker, _ = cell
    rng = np.random.default_rng(3)
    states = checker.robot.sample(rng, 400)
    states = states[checker.is_valid_batch(states)]
    a, b = states[:-1], states[:-1] + rng.uniform(0.05, 1.0, (len(states) - 1, 1)) * (states[1:] - states[:-1])
    scene = checker.kernel_scene()
    dof = checker.robot.dof
    q = np.empty((1, dof))
    work = (np.empty((scene[12], 3, 3)), np.empty((scene[12], 3)), np.empty((scene[3].shape[0], 4, 3)))
    fifo = tuple(np.empty(1400, dtype=np.int64) for _ in range(3))
    levers, relative = _levers(checker, scene)
    *_, grown, spread = kernel.scratch(np.asarray(checker.robot.lower, dtype=float), np.asarray(checker.robot.upper, dtype=float),
                                       checker.resolution, relative, scene)
    answers, evaluated, states = set(), 0, 0
    for x, y in zip(a, b):
        before = checker.checks
        valid = checker.is_motion_valid(x, y)
        count = kernel.motion(x, y, checker.resolution, q, work, fifo, scene)
        assert (count > 0) == valid and abs(count) == checker.checks - before
        fewer = kernel.swept(x, y, checker.resolution, q, work, fifo, scene, levers, grown, relative, spread)
        assert (fewer > 0) == valid
        if valid:
            evaluated, states = evaluated + fewer, states + count
        answers.add(valid)
    assert answers == {True, False}
    assert evaluated < states / 2  # the proved stretches spare most states of free motions


def test_swept_motions_answer_as_the_checker_near_contact(cell):
    """Property (seeded): motions that graze obstacles (ends just outside a colliding state) get the checker's answer."""
    checker, _ = cell
    rng = np.random.default_rng(9)
    scene = checker.kernel_scene()
    levers, relative = _levers(checker, scene)
    q, fifo = np.empty((1, 6)), tuple(np.empty(1400, dtype=np.int64) for _ in range(3))
    work = (np.empty((scene[12], 3, 3)), np.empty((scene[12], 3)), np.empty((scene[3].shape[0], 4, 3)))
    *_, grown, spread = kernel.scratch(np.asarray(checker.robot.lower, dtype=float), np.asarray(checker.robot.upper, dtype=float),
                                       checker.resolution, relative, scene)
    states = checker.robot.sample(rng, 3000)
    free = states[checker.is_valid_batch(states)]
    hit = states[~checker.is_valid_batch(states)]
    answers = set()
    for x, h in zip(free[:300], hit[:300]):
        for share in (0.02, 0.1, 0.3):  # toward the colliding state: ends near the contact
            y = x + share * (h - x)
            if not checker.is_valid(y):
                continue
            valid = checker.is_motion_valid(x, y)
            assert (kernel.swept(x, y, checker.resolution, q, work, fifo, scene, levers, grown, relative, spread) > 0) == valid
            answers.add(valid)
    assert answers == {True, False}


@pytest.mark.parametrize("swept", [True, False])
def test_solved_paths_are_valid_and_deterministic(cell, swept):
    checker, queries = cell
    planner = make_planner("rrtconnect-fast", swept=swept)
    for k, (start, goal) in enumerate(queries):
        result = planner.plan(checker, start, goal, time_limit=5.0, seed=k)
        assert result.success, result.reason
        assert np.array_equal(result.waypoints[0], start) and np.array_equal(result.waypoints[-1], goal)
        assert checker.is_path_valid(result.waypoints)
        assert result.collision_checks > 0 and result.validation_checks > 0
        again = planner.plan(checker, start, goal, time_limit=5.0, seed=k)
        np.testing.assert_array_equal(again.waypoints, result.waypoints)
        assert again.collision_checks == result.collision_checks
        if swept:  # the same answers to every motion: the same search
            exact = FastRRTConnect(swept=False).plan(checker, start, goal, time_limit=5.0, seed=k)
            np.testing.assert_array_equal(exact.waypoints, result.waypoints)


def test_simplified_paths_are_valid_and_no_longer(cell):
    checker, queries = cell
    raw, short = FastRRTConnect(), make_planner("rrtconnect-fast", simplify=True)
    for k, (start, goal) in enumerate(queries[:3]):
        a, b = raw.plan(checker, start, goal, 5.0, seed=k), short.plan(checker, start, goal, 5.0, seed=k)
        assert a.success and b.success
        assert checker.is_path_valid(b.waypoints)
        assert b.joint_path_length_rad <= a.joint_path_length_rad + 1e-9


def test_paths_are_valid_for_pybullet(cell):
    checker, queries = cell
    reference = CollisionChecker(checker.workspace, backend="pybullet")
    try:
        for k, (start, goal) in enumerate(queries[:2]):
            result = FastRRTConnect().plan(checker, start, goal, time_limit=5.0, seed=k)
            assert result.success and reference.is_path_valid(result.waypoints)
        with pytest.raises(InputError, match="rrtconnect"):
            FastRRTConnect().plan(reference, *queries[0], time_limit=1.0)
    finally:
        reference.close()


def test_refuses_colliding_ends(cell):
    checker, queries = cell
    states = checker.robot.sample(np.random.default_rng(8), 200)
    colliding = states[~checker.is_valid_batch(states)][0]
    start, goal = queries[0]
    for a, b in ((colliding, goal), (start, colliding)):
        result = FastRRTConnect().plan(checker, a, b, time_limit=1.0, seed=0)
        assert result.status == "refused" and "collision" in result.reason


def test_sample_cap_and_time_limit_end_the_search(cell):
    checker, queries = cell
    start, goal = queries[0]
    capped = [search(checker, a, b, time_limit=60.0, seed=seed, iterations=1) for a, b in queries for seed in range(4)]
    assert all(found.samples == 1 for found in capped)
    assert {found.status for found in capped} == {"solved", "failed"}  # some queries need more than one sample
    assert all((found.waypoints is None) == (found.status == "failed") for found in capped)
    result = FastRRTConnect(iterations=1).plan(checker, start, goal, time_limit=60.0, seed=0)
    assert result.status in ("failed", "solved") and result.collision_checks > 0
    # a spent time limit still gives one slice of the search, then stops (no timing asserted)
    quick = FastRRTConnect().plan(checker, start, goal, time_limit=1e-9, seed=0)
    assert quick.status in ("timeout", "solved")


def test_plans_around_the_workers_arm(worker):
    """With the arm at a pose, paths are valid for that view; a state only the arm blocks is refused."""
    checker, motion = worker
    rng = np.random.default_rng(5)
    for t in (motion.start + 2.0, motion.start + 7.5):
        view = checker.with_human(motion.at(t))
        static = checker.with_human(None)
        states = checker.robot.sample(rng, 3000)
        free = states[view.is_valid_batch(states)]
        blocked = states[static.is_valid_batch(states) & ~view.is_valid_batch(states)]
        result = FastRRTConnect().plan(view, free[0], free[1], time_limit=5.0, seed=1)
        assert result.success and view.is_path_valid(result.waypoints)
        if len(blocked):
            assert FastRRTConnect().plan(view, free[0], blocked[0], time_limit=1.0).status == "refused"
            assert FastRRTConnect().plan(static, free[0], blocked[0], time_limit=5.0, seed=1).success


def test_options_and_bench_rows():
    assert make_planner("rrtconnect-fast", simplify=True).simplify
    with pytest.raises(InputError, match="does not take"):
        make_planner("rrtconnect-fast", simplfy=True)
    with pytest.raises(InputError, match="iterations"):
        make_planner("rrtconnect-fast", iterations=-1)
    rows = make_rows([], ["rrtconnect", "rrtconnect-fast", "rrtconnect-fast-simplify"], [])
    assert [row.label for row in rows] == ["rrtconnect", "rrtconnect-fast", "rrtconnect-fast-simplify"]
    simplified = make_planner("rrtconnect-fast-simplify")
    assert simplified.simplify and simplified.name == "rrtconnect-fast-simplify"
    with pytest.raises(InputError, match="always shortens"):
        make_planner("rrtconnect-fast-simplify", simplify=False)


def test_kg_hybrid_closes_its_gap_with_it(cell):
    """kg-hybrid with ``gap="fast"``: stalled neural branches (a stand-in that walks into boxes) are joined by
    rrtconnect-fast; the stitched path is settled; a pybullet checker falls back to OMPL's RRTConnect."""
    from standin import StepToward

    checker, queries = cell
    planner = make_planner("kg-hybrid", model=StepToward(0.3), gap="fast", max_steps=3)
    repaired = 0
    for k, (start, goal) in enumerate(queries):
        result = planner.plan(checker, start, goal, time_limit=5.0, seed=k)
        assert result.success, result.reason
        assert checker.is_path_valid(result.waypoints)
        repaired += bool(result.repaired)
    assert repaired  # the gap was closed by the compiled search at least once
    reference = CollisionChecker(checker.workspace, backend="pybullet")
    try:
        assert planner.plan(reference, *queries[0], time_limit=5.0, seed=0).success
    finally:
        reference.close()
    with pytest.raises(InputError, match="gap"):
        make_planner("kg-hybrid", model=StepToward(0.3), gap="rrt")


def test_dynamic_row_is_there_when_named():
    from kgp.bench.dynamic import make_rows as dynamic_rows

    assert "rrtconnect-fast-replan" not in [row.label for row in dynamic_rows()]
    (row,) = dynamic_rows(["rrtconnect-fast-replan"])
    assert row.planner == "rrtconnect-fast-simplify" and row.replan and not row.needs_model


@pytest.mark.parametrize("robot", ["ur5", "arm6"])
def test_other_robots_plan_and_proofs_change_no_answer(robot):
    """Other robots (the UR5, a URDF arm): valid paths, and the search with proved stretches returns the path of
    the search that checks every state (the same answer to every motion)."""
    from conftest import REPO
    from kgp.world.workspace import Box, Workspace

    name = str(REPO / "tests" / "assets" / "arm6.urdf") if robot == "arm6" else robot
    workspace = Workspace("other-robot", robot=name, obstacles=(
        Box("table", (0.0, 0.0, -0.05), (1.6, 1.6, 0.1)), Box("pillar", (0.45, 0.0, 0.35), (0.12, 0.12, 0.7)),
        Box("shelf", (-0.3, 0.45, 0.4), (0.4, 0.2, 0.05), (0.0, 0.0, 0.5))))
    with CollisionChecker(workspace) as checker:
        rng = np.random.default_rng(2)
        roadmap = Roadmap(checker, RoadmapConfig(nodes=300, seed=2))
        for k in range(2):
            start, goal = random_query(checker, rng, roadmap=roadmap)
            fast = FastRRTConnect().plan(checker, start, goal, time_limit=5.0, seed=k)
            exact = FastRRTConnect(swept=False).plan(checker, start, goal, time_limit=5.0, seed=k)
            assert fast.success and checker.is_path_valid(fast.waypoints)
            np.testing.assert_array_equal(fast.waypoints, exact.waypoints)
