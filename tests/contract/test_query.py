"""kgp.contract.query.plan_query: the steps every planner family shares, asked of every registered planner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.contract.query import TIME_LIMIT, Claim, plan_query
from kgp.contract.result import PlanStatus
from kgp.errors import InputError
from kgp.planner.registry import make_planner, planner_names
from kgp.world.workspace import load_workspace
from standin import StepToward


@pytest.fixture(scope="module")
def checker():
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws03.yaml"))
    yield checker
    checker.close()


@pytest.mark.parametrize("limit", [0.0, -1.0, math.inf, math.nan])
def test_every_family_refuses_a_time_limit_that_is_not_a_positive_number_of_seconds(checker, limit):
    q = checker.robot.sample(np.random.default_rng(1), 2)
    for name in planner_names():
        with pytest.raises(InputError, match="time limit must be a positive number of seconds"):
            make_planner(name, model=StepToward()).plan(checker, q[0], q[1], time_limit=limit)


def test_every_family_refuses_an_end_outside_the_limits_alike(checker):
    """The same status, reason and checks whichever family, its compiled kernels included."""
    free = checker.robot.sample(np.random.default_rng(2), 50)
    free = free[checker.is_valid_batch(free)][0]
    outside = free.copy()
    outside[0] = checker.robot.upper[0] + 1.0
    seen = set()
    for name in planner_names():
        result = make_planner(name, model=StepToward()).plan(checker, free, outside, time_limit=1.0, seed=0)
        assert result.status == PlanStatus.REFUSED and result.planner == name
        seen.add((result.reason, result.collision_checks, result.validation_checks))
    assert seen == {("the goal is outside the joint limits", 1, 0)}


def test_a_claim_is_settled_and_a_timeout_reads_time_limit(checker):
    q = checker.robot.sample(np.random.default_rng(3), 40)
    start, goal = q[checker.is_valid_batch(q)][:2]
    asked = []

    def give_up(query):
        asked.append(query)
        return Claim(PlanStatus.TIMEOUT, network_calls=3)

    result = plan_query("test", checker, start, goal, 0.5, give_up, seed=7)
    assert result.status == PlanStatus.TIMEOUT and result.reason == TIME_LIMIT and result.network_calls == 3
    (query,) = asked
    assert query.seed == 7 and query.time_limit == 0.5 and query.deadline == query.started + 0.5
    assert np.array_equal(query.start, start) and query.checks_before <= checker.checks
    wrong = plan_query("test", checker, start, goal, 0.5, lambda query: Claim(waypoints=np.stack([start, start])))
    assert wrong.status == PlanStatus.INVALID and "goal" in wrong.reason
