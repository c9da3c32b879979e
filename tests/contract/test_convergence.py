"""The convergence stop of anytime planners: the rule on seeded cost histories, then real OMPL solves."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.contract.convergence import Convergence, ConvergenceError, convergence_spec, parse_convergence
from kgp.contract.ompl import PLANNERS, plan_ompl
from kgp.errors import InputError
from kgp.oracle.problems import make_problem
from kgp.world.workspace import load_workspace

ANYTIME = [name for name, spec in PLANNERS.items() if spec.anytime]


@pytest.mark.parametrize(
    "text",
    ["", "0.01", "0.01:0.1:3", "a:0.1", "0.01:b", "nan:0.1", "0.01:inf", "-0.01:0.1", "1:0.1", "1.5:0.1", "0.01:0",
     "0.01:-1", "0.01:3601", "0.01:" + "9" * 400],
)
def test_bad_rules_are_refused_in_one_line(text):
    with pytest.raises(ConvergenceError) as error:
        parse_convergence(text)
    assert isinstance(error.value, InputError) and "\n" not in str(error.value) and len(str(error.value)) < 200


def test_rules_round_trip_through_their_spelling():
    rng = np.random.default_rng(3)
    assert parse_convergence("off") is None and parse_convergence(" OFF ") is None and convergence_spec(None) == "off"
    for rel, window in zip(rng.uniform(0, 1, 200), rng.uniform(1e-3, 100, 200)):
        rule = Convergence(float(rel), float(window))
        assert parse_convergence(rule.spec) == rule and parse_convergence(f" {rel}:{window} ") == rule
    assert Convergence(0, 1).spec == "0.0:1.0" and parse_convergence("0.010:0.20").spec == "0.01:0.2"
    with pytest.raises(ConvergenceError):
        Convergence(0.01, 0.1, poll_s=0.2)  # a poll interval longer than the window could not see it


def reference_stop(times: np.ndarray, costs: np.ndarray, rule: Convergence) -> float | None:
    """When the rule must stop on this history, by brute force over every observation."""
    finite = np.isfinite(costs)
    if not finite.any():
        return None
    first = times[np.argmax(finite)]
    for t, cost in zip(times, costs):
        if np.isfinite(cost) and t - first >= rule.window_s:
            before = costs[(times <= t - rule.window_s) & finite][-1]
            if before - cost <= rule.rel * before:
                return float(t)
    return None


def test_the_rule_stops_exactly_where_its_definition_says_on_random_histories():
    """Seeded cost histories (no solution for a while, then falls of random size at random times)."""
    rng = np.random.default_rng(11)
    stops = 0
    for _ in range(400):
        rule = Convergence(float(rng.choice([0.0, rng.uniform(0, 0.2)])), float(rng.uniform(0.01, 0.3)), poll_s=0.001)
        times = np.cumsum(rng.uniform(0.0005, 0.02, 200))
        falls = np.where(rng.random(200) < rng.uniform(0.02, 0.5), rng.uniform(0, 0.3, 200), 0.0)
        costs = rng.uniform(5, 20) * np.cumprod(1 - falls)
        costs[: rng.integers(0, 60)] = math.inf  # no exact solution yet
        watch = rule.watch()
        stopped = next((float(t) for t, c in zip(times, costs) if watch.observe(float(t), float(c))), None)
        assert stopped == reference_stop(times, costs, rule)
        assert watch.stopped_s == stopped
        if stopped is not None:
            stops += 1
            assert watch.first_solution_s is not None and stopped >= watch.first_solution_s + rule.window_s
            assert watch.observe(stopped + 1.0, 0.0)  # once stopped, it stays stopped
    assert 50 < stops < 400  # both outcomes were exercised


@pytest.fixture(scope="module")
def query():
    """A seeded oracle problem in ws02 (RRT* finds its first path in milliseconds) and its checker."""
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws02.yaml"))
    problem = make_problem(checker, 3, 1, 0)
    yield checker, problem.start, problem.goal
    checker.close()


@pytest.mark.parametrize("planner", ANYTIME)
def test_the_stop_ends_an_easy_solve_long_before_its_budget(query, planner):
    checker, start, goal = query
    budget = 5.0
    # rel 0.9: converged unless the cost fell by 90% in 50 ms, i.e. about 50 ms after the first path
    watch = Convergence(0.9, 0.05).watch()
    result = plan_ompl(checker, start, goal, planner, budget, converge=watch)
    assert result.success, result.reason
    assert watch.converged and watch.first_solution_s is not None
    assert watch.stopped_s >= watch.first_solution_s + 0.05
    assert watch.stopped_s < 0.5 * budget and result.planning_time_s < budget  # the rule, not the budget, ended it
    assert math.isfinite(watch.best_cost) and watch.reads >= 2


def test_the_stop_never_fires_before_a_first_solution(query):
    """RRT* held to 0.1 mrad steps cannot reach the goal in its budget: the watch reads on, and never stops it."""
    checker, start, goal = query
    watch = Convergence(0.9, 0.01, poll_s=0.001).watch()
    result = plan_ompl(checker, start, goal, "rrtstar", 0.3, converge=watch, configure=lambda planner: planner.setRange(1e-4))
    assert not result.success and np.max(np.abs(goal - start)) > 0.5
    assert watch.reads > 10 and watch.first_solution_s is None and not watch.converged and math.isinf(watch.best_cost)


def test_a_callers_stop_still_ends_the_solve_beside_the_rule(query):
    checker, start, goal = query
    calls = []

    def stop() -> bool:
        calls.append(1)
        return len(calls) > 200

    watch = Convergence(0.0, 3600.0).watch()  # would never stop within the budget
    result = plan_ompl(checker, start, goal, "rrtstar", 5.0, converge=watch, stop=stop)
    assert len(calls) > 200 and not watch.converged and result.planning_time_s < 5.0


def test_a_planner_that_is_not_anytime_is_refused(query):
    checker, start, goal = query
    for planner in (name for name in PLANNERS if name not in ANYTIME):
        with pytest.raises(InputError, match="anytime planner"):
            plan_ompl(checker, start, goal, planner, 0.1, converge=Convergence(0.01, 0.1))
