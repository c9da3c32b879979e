"""The OMPL registry: every planner runs through the same checked joint space; only exact, valid paths count."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.collision import CollisionChecker, interpolate
from kgp.contract.ompl import PLANNERS, get_planner, plan_ompl
from kgp.contract.result import PlanStatus, validate_path
from kgp.errors import InputError
from kgp.oracle.problems import make_problem

SOLVED, APPROXIMATE, FAILED, TIMEOUT = PlanStatus.SOLVED, PlanStatus.APPROXIMATE, PlanStatus.FAILED, PlanStatus.TIMEOUT


@pytest.fixture
def problem(shipped, make_checker):
    checker = make_checker(shipped[1])
    return checker, make_problem(checker, 3, 1, 0)


@pytest.mark.parametrize("name", [n for n in PLANNERS if n != "bfmt"])
def test_solved_paths_are_exact_and_revalidate(name, problem):
    checker, p = problem
    result = plan_ompl(checker, p.start, p.goal, name, time_limit=0.5)
    assert result.status in (SOLVED, APPROXIMATE, TIMEOUT, FAILED)
    if result.status == SOLVED:
        assert np.array_equal(result.waypoints[0], p.start)
        assert np.array_equal(result.waypoints[-1], p.goal)
        assert checker.is_path_valid(result.waypoints)
        assert result.ee_path_length_m > 0 and result.joint_path_length_rad >= np.linalg.norm(p.goal - p.start) - 1e-9
        assert result.validation_checks > 0 and result.validation_time_s > 0
    assert result.collision_checks > 0 and result.planning_time_s > 0


def test_bfmt_runs_with_configured_samples(problem):
    checker, p = problem
    result = plan_ompl(checker, p.start, p.goal, "bfmt", time_limit=0.5, configure=lambda planner: planner.setNumSamples(200))
    assert result.status in (SOLVED, APPROXIMATE, TIMEOUT, FAILED)


class WalledChecker(CollisionChecker):
    """The real checker plus a wall in joint space: shoulder pan within 0.1 rad of 0 collides.

    Every path from q0 < 0 to q0 > 0 crosses the wall, so such a goal is enclosed:
    RRT* can only return an approximate path that stops at the wall.
    """

    def is_valid(self, q) -> bool:
        return abs(float(q[0])) > 0.1 and super().is_valid(q)

    def is_motion_valid(self, q0, q1) -> bool:
        states = interpolate(q0, q1, self.resolution)
        return bool(np.all(np.abs(states[1:, 0]) > 0.1)) and super().is_motion_valid(q0, q1)


def test_enclosed_goal_is_recorded_approximate_never_solved(make_workspace):
    with WalledChecker(make_workspace(table=False, name="walled")) as checker:
        start = np.array([-1.0, -1.57, 0.0, -1.57, 0.0, 0.0])
        goal = np.array([1.0, -1.57, 0.0, -1.57, 0.0, 0.0])
        assert checker.is_valid(start) and checker.is_valid(goal)
        result = plan_ompl(checker, start, goal, "rrtstar", time_limit=0.3)
    assert result.status == APPROXIMATE
    assert not result.success and np.isnan(result.ee_path_length_m) and len(result.waypoints) == 0
    # the path that stops short is kept for diagnosis only
    assert len(result.rejected_waypoints) and not np.array_equal(result.rejected_waypoints[-1], goal)


def test_tiny_time_limit_does_not_fake_a_success(problem):
    checker, p = problem
    result = plan_ompl(checker, p.start, p.goal, "rrtstar", time_limit=0.001)
    assert result.status != SOLVED or (np.array_equal(result.waypoints[-1], p.goal) and checker.is_path_valid(result.waypoints))


def test_validate_path_requires_exact_endpoints(problem):
    checker, p = problem
    path = np.stack([p.start, p.goal])
    assert validate_path(checker, path, p.start, p.goal) != ""  # the straight motion collides (non-trivial)
    assert "start" in validate_path(checker, path + 1e-12, p.start, p.goal)
    shifted = path.copy()
    shifted[-1] = shifted[-1] + 1e-9
    assert "goal" in validate_path(checker, shifted, p.start, p.goal)


def test_unknown_planner_lists_the_allowed_ones():
    with pytest.raises(InputError, match="allowed: rrtstar, rrt, rrtconnect, bfmt, bitstar, informed-rrtstar"):
        get_planner("prm")



def test_a_solve_that_spends_the_whole_limit_leaves_no_simplification_within_it(problem):
    # RRT* is anytime: it uses all of its limit, so a simplification bounded by
    # what the solve left must not run (OMPL would read a budget of 0 as "no limit")
    checker, p = problem
    result = plan_ompl(checker, p.start, p.goal, "rrtstar", time_limit=1.0, simplify=True, within_limit=True)
    assert result.status == SOLVED
    assert result.simplification_time_s == 0.0


def test_the_simplification_budget_is_the_one_given(problem):
    checker, p = problem
    skipped = plan_ompl(checker, p.start, p.goal, "rrtconnect", time_limit=1.0, simplify=True, simplify_time=0.0)
    ran = plan_ompl(checker, p.start, p.goal, "rrtconnect", time_limit=1.0, simplify=True, simplify_time=1.0)
    assert skipped.status == ran.status == SOLVED
    assert skipped.simplification_time_s == 0.0 and ran.simplification_time_s > 0.0
