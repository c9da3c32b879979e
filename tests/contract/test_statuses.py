"""One status per outcome in every planner family (docs/formats.md, "Planning statuses"): ``timeout`` when the
time limit ran out without a path, ``failed`` when a planner gave up before it, whichever family planned."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.bench.ompldb import STATUS_ENUM, _value
from kgp.bench.problems import fresh_problems
from kgp.collision import CollisionChecker
from kgp.contract.ompl import plan_ompl
from kgp.contract.result import PlanResult, PlanStatus
from kgp.planner import hybrid
from kgp.planner.registry import make_planner, planner_names
from kgp.planner.rrtconnect import Search
from kgp.world.workspace import load_workspace
from standin import StepToward


class Stuck(CollisionChecker):
    """Every state valid, no motion: no OMPL planner leaves its start, whatever its time."""

    def is_motion_valid(self, q0, q1) -> bool:
        return False


@pytest.fixture(scope="module")
def cell():
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws02.yaml"))
    yield checker, fresh_problems([checker.workspace], per=1, seed=3).problems[0]
    checker.close()


@pytest.fixture(scope="module")
def stuck(cell):
    """The cell's checker with no motion free, and the cell's query (both ends free)."""
    checker, problem = cell
    blocked = Stuck(checker.workspace)
    yield blocked, problem.start, problem.goal
    blocked.close()


def test_an_ompl_solve_that_runs_out_of_time_is_a_timeout(stuck):
    result = plan_ompl(*stuck, "rrtconnect", time_limit=0.05)
    assert result.status == PlanStatus.TIMEOUT and result.reason == "time limit"
    assert result.ompl_status == "Timeout" and not result.success


def test_an_ompl_solve_that_ends_before_its_limit_failed(stuck):
    """OMPL says Timeout here too; the time limit was not what ended these solves."""
    stopped = plan_ompl(*stuck, "rrtconnect", time_limit=30.0, stop=lambda: True)
    assert stopped.status == PlanStatus.FAILED and stopped.planning_time_s < 5.0

    def batch(bfmt) -> None:  # no new samples once spent
        bfmt.setNumSamples(50)
        bfmt.setExtendedFMT(False)

    spent = plan_ompl(*stuck, "bfmt", time_limit=30.0, configure=batch)
    assert spent.status == PlanStatus.FAILED and spent.planning_time_s < 5.0  # its sample batch spent
    assert "before the time limit" in spent.reason


def test_a_spent_time_limit_is_a_timeout_in_every_family(cell):
    """A limit too short for anything: never ``failed``, whichever planner (a quick one may still solve)."""
    checker, problem = cell
    for name in planner_names():
        planner = make_planner(name, model=StepToward())
        result = planner.plan(checker, problem.start, problem.goal, time_limit=1e-9, seed=0)
        assert result.status in ("timeout", "solved", "approximate"), (name, result.status, result.reason)


@pytest.mark.parametrize("gap", ["ompl", "fast"])
@pytest.mark.parametrize("status, reason", [("timeout", "time limit"), ("failed", "no path in 9 samples")])
def test_kg_hybrid_takes_its_gaps_status(cell, monkeypatch, gap, status, reason):
    """kg-hybrid's gap RRTConnect has the query's remaining time: its timeout is the query's, giving up a failure."""
    checker, problem = cell
    status = PlanStatus(status)
    monkeypatch.setattr(hybrid.rrtconnect, "search", lambda *args, **kwargs: Search(None, status, reason, 0, 9))
    given_up = PlanResult("rrtconnect", status, np.zeros((0, 6)), 0.0, reason=reason)
    monkeypatch.setattr(hybrid.ompl, "plan_ompl", lambda *args, **kwargs: given_up)
    result = make_planner("kg-hybrid", model=StepToward(step=0.05), max_steps=1, gap=gap).plan(  # cannot connect
        checker, problem.start, problem.goal, time_limit=5.0, seed=0)
    assert result.status == status, result.reason


def test_the_ompl_database_keeps_the_two_apart():
    assert STATUS_ENUM[int(_value("status", {"status": "timeout"}))] == "Timeout"
    for calls in (0, 12):  # a neural planner's failure and any other's alike
        assert STATUS_ENUM[int(_value("status", {"status": "failed", "network_calls": calls}))] == "Abort"
