"""kg-b's tool-axis retreat (kgp.planner.retreat) on seeded task goals of the scene families: real IK, real checker."""

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.planner.kg import RETREAT_M, KGOptions
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner
from kgp.planner.retreat import (
    ATTEMPTS,
    CONE_DEG,
    DROP_M,
    HOP_M,
    LIFT_M,
    STEP_M,
    STEP_TURN,
    TUCK_M,
    back,
    move,
    moves,
)
from kgp.sampling.task_queries import stow_start, task_goal
from kgp.scenes import make_workspace


@pytest.fixture(scope="module", params=["shelf", "bin", "table-under"])
def checker(request):
    with CollisionChecker(make_workspace(request.param, 1001), backend="fast") as checking:
        yield checking


def _assert_steps(checker, q, chain):
    """Every step of a move within STEP_TURN of the one before and a valid straight motion from it."""
    at = q
    for step in chain:
        assert np.abs(step - at).max() <= STEP_TURN and checker.is_motion_valid(at, step)
        at = step


def test_a_retreat_moves_tool0_straight_back_along_its_axis_in_checked_steps(checker):
    rng = np.random.default_rng(3)
    moved = whole = 0
    for _ in range(12):
        q = task_goal(checker, rng)
        before = checker.robot.link_frames(q)[7]
        chain = move(checker, q, -RETREAT_M * before[:3, 2])
        cone = back(checker, q, RETREAT_M)  # the axis' own move where that goes the whole way
        if not chain:
            continue
        moved += 1
        _assert_steps(checker, q, chain)
        assert len(chain) <= int(np.ceil(RETREAT_M / STEP_M - 1e-9))
        for step in chain:  # on the line, the orientation kept
            after = checker.robot.link_frames(step)[7]
            away = before[:3, 3] - after[:3, 3]
            along = float(away @ before[:3, 2])
            assert 0 < along <= RETREAT_M + 1e-6
            np.testing.assert_allclose(away, along * before[:3, 2], atol=1e-6)
            np.testing.assert_allclose(after[:3, :3], before[:3, :3], atol=1e-6)
        if abs(along - RETREAT_M) < 1e-6:
            whole += 1
            assert len(cone) == len(chain) and all(np.array_equal(x, y) for x, y in zip(cone, chain))
    assert moved >= 6 and whole >= 1  # most task goals have room behind them


def test_where_the_axis_is_blocked_the_retreat_takes_the_farthest_line_of_the_cone(checker):
    rng = np.random.default_rng(11)
    tilted = 0
    for _ in range(16):
        q = task_goal(checker, rng)
        before = checker.robot.link_frames(q)[7]
        straight = move(checker, q, -RETREAT_M * before[:3, 2])
        chain = back(checker, q, RETREAT_M)
        assert len(chain) >= len(straight)
        _assert_steps(checker, q, chain)
        if len(chain) == len(straight):
            continue
        tilted += 1
        ends = np.array([checker.robot.link_frames(step)[7][:3, 3] for step in chain]) - before[:3, 3]
        line = ends[-1] / np.linalg.norm(ends[-1])
        np.testing.assert_allclose(ends - np.outer(ends @ line, line), 0.0, atol=1e-6)  # one straight line
        angle = np.degrees(np.arccos(np.clip(-line @ before[:3, 2], -1.0, 1.0)))
        assert min(abs(angle - deg) for deg in CONE_DEG) < 1e-4  # one of the cone's tilts
        assert np.linalg.norm(ends[-1]) <= RETREAT_M + 1e-6
    assert tilted >= 1


def test_no_step_of_a_move_begins_after_the_deadline(checker):
    q = task_goal(checker, np.random.default_rng(12))
    assert moves(checker, q, RETREAT_M, ATTEMPTS[0], deadline=0.0) == []
    assert back(checker, q, RETREAT_M, deadline=0.0) == []


def _after_the_retreat(checker, q, leg):
    """tool0's positions where the retreat ends and where ``leg`` after it ends, or None where the leg does not
    move; every step checked, the retreat's steps the first ones."""
    retreated = moves(checker, q, RETREAT_M, (("back", 1.0),))
    steps = moves(checker, q, RETREAT_M, (("back", 1.0), leg))
    _assert_steps(checker, q, steps)
    assert len(steps) >= len(retreated)
    for a, b in zip(retreated, steps):  # the retreat's steps first, the same ones
        np.testing.assert_array_equal(a, b)
    if len(steps) == len(retreated):
        return None
    return (checker.robot.link_frames(retreated[-1] if retreated else q)[7][:3, 3],
            checker.robot.link_frames(steps[-1])[7][:3, 3])


def test_the_lifted_move_goes_straight_up_from_the_retreat(checker):
    rng = np.random.default_rng(7)
    lifted = 0
    for _ in range(12):
        ends = _after_the_retreat(checker, task_goal(checker, rng), ("up", LIFT_M))
        if ends is not None:
            lifted += 1
            low, high = ends
            assert 0 < high[2] - low[2] <= LIFT_M + 1e-6
            np.testing.assert_allclose(high[:2], low[:2], atol=1e-6)  # straight up
    assert lifted >= 4


def test_the_tucked_move_draws_tool0_in_toward_the_base_s_axis_at_its_height(checker):
    rng = np.random.default_rng(7)
    tucked = 0
    for _ in range(12):
        ends = _after_the_retreat(checker, task_goal(checker, rng), ("in", TUCK_M))
        if ends is not None:
            tucked += 1
            out, drawn = ends
            inward = np.linalg.norm(out[:2]) - np.linalg.norm(drawn[:2])
            assert 0 < inward <= TUCK_M + 1e-6  # in (a part of the way where the whole is not free)
            assert abs(drawn[2] - out[2]) < 1e-6  # level
            assert abs(out[0] * drawn[1] - out[1] * drawn[0]) < 1e-6  # toward the axis
    assert tucked >= 2  # a board beside the retreat's end often blocks the line in (shelf, table-under)
    assert ATTEMPTS == ((("back", 1.0), ("up", HOP_M), ("in", TUCK_M)), (("back", 1.0),), (("back", 1.0), ("up", LIFT_M)),
                        (("back", 1.0), ("in", TUCK_M)), (("back", 0.5),), (("back", 1.0), ("up", -DROP_M), ("in", TUCK_M)))


def test_no_distance_or_no_way_back_leaves_the_end_where_it_is(checker):
    q = task_goal(checker, np.random.default_rng(4))
    assert back(checker, q, 0.0) == []
    rng = np.random.default_rng(6)
    robot = checker.robot
    buried = next(q for q in rng.uniform(robot.lower_array, robot.upper_array, (500, 6)) if not checker.is_valid(q))
    assert back(checker, buried, RETREAT_M) == []  # no straight motion out of a collision is valid


def test_kg_b_plans_through_the_retreats_and_returns_the_query_s_own_ends(checker):
    model = resolve_model("kg-general", "ur5e")
    rng = np.random.default_rng(5)
    for name in ("kg-b", "kg-b-fast"):
        planner = make_planner(name, model=model)
        assert planner.options.retreat == RETREAT_M
        solved = 0
        for _ in range(10):
            start, goal = stow_start(checker, rng), task_goal(checker, rng)
            result = planner.plan(checker, start, goal, time_limit=1.0, seed=0)
            if result.success:  # settle() re-validated it
                solved += 1
                np.testing.assert_array_equal(result.waypoints[0], start)
                np.testing.assert_array_equal(result.waypoints[-1], goal)
                assert all(checker.is_motion_valid(a, b) for a, b in zip(result.waypoints[:-1], result.waypoints[1:]))
        assert solved >= 4  # of 10 (table-under, the hardest: 68.5% of 200 held-out queries)


def test_the_paper_s_planners_do_not_retreat_and_a_bad_distance_is_refused():
    model = resolve_model("kg-general", "ur5e")
    for name in ("kg-b-paper", "kg-a-paper", "kg-a", "kg-hybrid"):
        assert make_planner(name, model=model).options.retreat == 0.0
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(InputError, match="retreat"):
            KGOptions(retreat=bad)


def test_moves_shared_between_searches_are_the_moves_made_afresh(checker):
    rng = np.random.default_rng(9)
    for _ in range(6):
        q = task_goal(checker, rng)
        reached: dict = {}
        for legs in ATTEMPTS:  # as second_attempt asks them, one cache per end
            shared, fresh = moves(checker, q, RETREAT_M, legs, reached), moves(checker, q, RETREAT_M, legs)
            assert len(shared) == len(fresh)
            for a, b in zip(shared, fresh):
                np.testing.assert_array_equal(a, b)
        assert (("back", 1.0),) in reached
