"""kg-b's tool-axis retreat (kgp.planner.retreat) on seeded task goals of the scene families: real IK, real checker."""

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.planner.kg import RETREAT_M, KGOptions
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner
from kgp.planner.retreat import ATTEMPTS, FRACTIONS, LIFT_M, MOST_TURN, TUCK_M, moves, retreat
from kgp.sampling.task_queries import stow_start, task_goal
from kgp.scenes import make_workspace


@pytest.fixture(scope="module", params=["shelf", "bin", "table-under"])
def checker(request):
    with CollisionChecker(make_workspace(request.param, 1001), backend="fast") as checking:
        yield checking


def test_a_retreat_moves_tool0_back_along_its_axis(checker):
    rng = np.random.default_rng(3)
    moved = exact = 0
    for _ in range(12):
        q = task_goal(checker, rng)
        r = retreat(checker, q, RETREAT_M)
        if np.array_equal(r, q):
            continue
        moved += 1
        before, after = checker.robot.link_frames(q)[7], checker.robot.link_frames(r)[7]
        back = before[:3, 3] - after[:3, 3]
        along = float(back @ before[:3, 2])
        assert along > 0.25 * FRACTIONS[-1] * RETREAT_M  # backwards along the axis
        assert np.linalg.norm(back - along * before[:3, 2]) < 0.5 * along  # mostly along it
        if abs(along - RETREAT_M) < 1e-6:  # the whole way: the IK solution itself, the same orientation
            exact += 1
            np.testing.assert_allclose(back, along * before[:3, 2], atol=1e-6)
            np.testing.assert_allclose(after[:3, :3], before[:3, :3], atol=1e-6)
        assert np.abs(r - q).max() <= MOST_TURN
        assert checker.is_valid(r) and checker.is_motion_valid(q, r)
    assert moved >= 6 and exact >= 1  # most task goals have room behind them


def test_the_lifted_move_goes_up_from_the_retreat_and_each_leg_is_a_valid_motion(checker):
    rng = np.random.default_rng(7)
    lifted = 0
    for _ in range(12):
        q = task_goal(checker, rng)
        legs = moves(checker, q, RETREAT_M, (("back", 1.0), ("up", LIFT_M)))
        assert len(legs) <= 2
        at = q
        for leg in legs:
            assert not np.array_equal(leg, at) and checker.is_motion_valid(at, leg)
            at = leg
        if len(legs) == 2:
            lifted += 1
            low, high = (checker.robot.link_frames(leg)[7][:3, 3] for leg in legs)
            assert high[2] - low[2] > 0.25 * FRACTIONS[-1] * LIFT_M  # up
            assert np.linalg.norm((high - low)[:2]) < high[2] - low[2]  # mostly straight up
        back = retreat(checker, q, RETREAT_M)
        no_lift = moves(checker, q, RETREAT_M, (("back", 1.0),))  # the retreat alone, where it moved
        assert len(no_lift) == (0 if np.array_equal(back, q) else 1)
        if no_lift:
            np.testing.assert_array_equal(no_lift[0], back)
    assert lifted >= 4


def test_the_tucked_move_draws_tool0_in_toward_the_base_s_axis_at_its_height(checker):
    rng = np.random.default_rng(8)
    tucked = 0
    for _ in range(12):
        q = task_goal(checker, rng)
        legs = moves(checker, q, RETREAT_M, (("back", 1.0), ("in", TUCK_M)))
        if len(legs) == 2:
            tucked += 1
            out, drawn = (checker.robot.link_frames(leg)[7][:3, 3] for leg in legs)
            inward = np.linalg.norm(out[:2]) - np.linalg.norm(drawn[:2])
            assert inward > 0  # in (a part of the way where the whole is not free)
            assert abs(drawn[2] - out[2]) < max(0.5 * inward, 0.02)  # about level
            assert checker.is_motion_valid(q, legs[0]) and checker.is_motion_valid(legs[0], legs[1])
    assert tucked >= 3
    assert [legs[0] for legs in ATTEMPTS] == [("back", 1.0), ("back", 0.5), ("back", 1.0), ("back", 1.0)]


def test_no_distance_or_no_way_back_leaves_the_end_where_it_is(checker):
    q = task_goal(checker, np.random.default_rng(4))
    assert retreat(checker, q, 0.0) is q
    rng = np.random.default_rng(6)
    robot = checker.robot
    buried = next(q for q in rng.uniform(robot.lower_array, robot.upper_array, (500, 6)) if not checker.is_valid(q))
    assert retreat(checker, buried, RETREAT_M) is buried  # no straight motion out of a collision is valid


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
