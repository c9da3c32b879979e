"""A query whose start or goal cannot be part of any path is refused by every planner kind, at once."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.contract.result import PlanStatus, query_problem
from kgp.planner.registry import make_planner
from kgp.world.workspace import load_workspace
from standin import StepToward

KINDS = ["kg-a", "kg-b", "kg-b-paper", "kg-hybrid", "rrtconnect", "rrtstar"]


@pytest.fixture(scope="module")
def endpoints():
    """(checker, a free configuration, a configuration in collision), found on seeded random samples."""
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws03.yaml"))
    rng = np.random.default_rng(5)
    samples = checker.robot.sample(rng, 400)
    valid = checker.is_valid_batch(samples)
    assert valid.any() and not valid.all()
    yield checker, samples[valid][0], samples[~valid][0]
    checker.close()


def _planner(name: str):
    return make_planner(name, model=StepToward())


@pytest.mark.parametrize("name", KINDS)
@pytest.mark.parametrize("bad_end", ["start", "goal"])
def test_an_endpoint_in_collision_is_refused_without_planning(endpoints, name, bad_end):
    checker, free, touching = endpoints
    start, goal = (touching, free) if bad_end == "start" else (free, touching)
    result = _planner(name).plan(checker, start, goal, time_limit=5.0)
    assert result.status is PlanStatus.REFUSED and not result.success
    assert result.reason == f"the {bad_end} is in collision"
    assert result.waypoints.shape == (0, 6)
    assert result.planning_time_s < 1.0  # not the 5 s an OMPL planner spends failing to sample a tree
    assert result.collision_checks <= 2


@pytest.mark.parametrize("name", KINDS)
def test_an_endpoint_outside_the_limits_is_refused(endpoints, name):
    checker, free, _ = endpoints
    outside = free.copy()
    outside[2] = checker.robot.upper_array[2] + 0.1
    for start, goal, end in ((outside, free, "start"), (free, outside, "goal")):
        result = _planner(name).plan(checker, start, goal, time_limit=5.0)
        assert result.status is PlanStatus.REFUSED and result.reason == f"the {end} is outside the joint limits"


def test_query_problem_is_empty_exactly_when_both_ends_are_valid(endpoints):
    checker, free, touching = endpoints
    rng = np.random.default_rng(11)
    for q in checker.robot.sample(rng, 50):
        expected = checker.is_valid(q) and checker.is_valid(free)
        assert (query_problem(checker, q, free) == "") == expected
    assert query_problem(checker, free, free) == ""
    assert query_problem(checker, free, np.full(6, np.nan)) == "the goal is outside the joint limits"
    assert query_problem(checker, touching, free) == "the start is in collision"
