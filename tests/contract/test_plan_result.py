"""The planning contract: one status enum, one result type, one counts convention for every planner kind."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker, interpolate
from kgp.contract.ompl import seed_ompl
from kgp.contract.result import PlanResult, PlanStatus, settle
from kgp.errors import InputError
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner, planner_names
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace
from standin import StepToward

#: One of each kind: the neural planners share kg's code, OMPL's share plan_ompl's (simplified, as the straight
#: path is there).
KINDS = {"kg-a": {}, "kg-b": {}, "kg-hybrid": {}, "rrtconnect": {"simplify": True}, "rrt": {"simplify": True}}


@pytest.fixture(scope="module")
def straight_queries():
    """Seeded random queries whose straight motion is free: every planner can return [start, goal]."""
    seed_ompl(7)
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws02.yaml"))
    rng = np.random.default_rng(31)
    roadmap = Roadmap(checker, RoadmapConfig(nodes=600, seed=31))
    queries = []
    for _ in range(200):  # about a third of reachable pairs in ws02 are joined straight
        start, goal = random_query(checker, rng, allow_trivial=True, roadmap=roadmap)
        if checker.is_motion_valid(start, goal):
            queries.append((start, goal))
            if len(queries) == 3:
                break
    assert len(queries) == 3, "ws02 should have straight solvable queries"
    yield checker, queries
    checker.close()


def _planner(name: str):
    return make_planner(name, model=StepToward(), **KINDS[name])


def test_statuses_keep_the_strings_files_hold():
    assert [s.value for s in PlanStatus] == ["solved", "failed", "timeout", "invalid", "approximate", "refused"]
    assert PlanStatus.SOLVED == "solved" and f"{PlanStatus.TIMEOUT}" == "timeout" and str(PlanStatus.INVALID) == "invalid"
    assert json.dumps({"status": PlanStatus.APPROXIMATE}) == '{"status": "approximate"}'
    assert np.array([PlanStatus.FAILED], dtype=str)[0] == "failed"
    assert PlanResult("rrt", "solved", np.zeros((2, 6)), 0.1).status is PlanStatus.SOLVED
    with pytest.raises(ValueError):
        PlanResult("rrt", "done", np.zeros((0, 6)), 0.1)


@pytest.mark.parametrize("name", KINDS)
def test_counts_follow_one_convention(straight_queries, name):
    """collision_checks are the planner's, validation_checks the acceptance's; together they are all the checker did."""
    checker, queries = straight_queries
    planner = _planner(name)
    for start, goal in queries:
        before = checker.checks
        result = planner.plan(checker, start, goal, time_limit=2.0)
        assert result.success and np.array_equal(result.waypoints, np.stack([start, goal]))
        assert result.collision_checks > 0
        assert result.collision_checks + result.validation_checks == checker.checks - before
        assert result.validation_time_s > 0 and result.total_time_s >= result.planning_time_s
        assert 0.0 <= result.simplification_time_s <= result.planning_time_s


def test_equal_work_counts_equal_across_planner_kinds(straight_queries):
    """The same straight solvable query through a neural planner and an OMPL planner: the same path,
    validated by the same function, reports the same validation_checks (the states of its densified segment)."""
    checker, queries = straight_queries
    for start, goal in queries:
        results = {name: _planner(name).plan(checker, start, goal, time_limit=2.0) for name in KINDS}
        states = len(interpolate(start, goal, checker.resolution))
        counts = {name: r.validation_checks for name, r in results.items()}
        assert set(counts.values()) == {counts["kg-b"]}, counts
        assert states <= counts["kg-b"] <= states + 1  # the segment's states (and the start once)
        lengths = {r.ee_path_length_m for r in results.values()}
        assert len(lengths) == 1 and math.isfinite(lengths.pop())


def test_settle_rejects_and_keeps_the_claim_for_diagnosis(straight_queries):
    checker, queries = straight_queries
    start, goal = queries[0]
    off = np.stack([start, goal + 1e-9])
    result = settle("rrt", checker, start, goal, off, planning_time_s=0.01, collision_checks=5)
    assert result.status == PlanStatus.INVALID and "goal" in result.reason
    assert len(result.waypoints) == 0 and np.array_equal(result.rejected_waypoints, off)
    assert result.collision_checks == 5 and result.planning_time_s == 0.01
    failed = settle("kg-b", checker, start, goal, None, status="failed", reason="step budget spent",
                    planning_time_s=0.02, collision_checks=3)
    assert failed.status == PlanStatus.FAILED and failed.validation_checks == 0 and math.isnan(failed.ee_path_length_m)


def test_the_registry_refuses_unknown_options():
    """A typo in an option must not silently do nothing (the OMPL factory used to swallow **_ignored)."""
    with pytest.raises(InputError, match=r"'rrtconnect' does not take simplfy; allowed: simplify"):
        make_planner("rrtconnect", simplfy=True)
    with pytest.raises(InputError, match=r"'kg-b' does not take max_step;"):
        make_planner("kg-b", model=StepToward(), max_step=3)
    assert make_planner("kg-b", model=StepToward(), max_steps=3).options.max_steps == 3
    # OMPL's planners, MoveIt's default pipeline over RRTConnect, and kgp's own RRTConnect
    assert {"rrtstar", "rrt", "rrtconnect", "bfmt", "bitstar", "informed-rrtstar", "rrtconnect-simplify"} <= set(
        planner_names(needs_model=False))


@pytest.fixture(scope="module")
def bent_paths(straight_queries):
    """Seeded queries whose straight motion collides, each with the multi-segment path RRTConnect found."""
    checker, _ = straight_queries
    rng = np.random.default_rng(47)
    roadmap = Roadmap(checker, RoadmapConfig(nodes=600, seed=47))
    found = []
    while len(found) < 3:
        start, goal = random_query(checker, rng, roadmap=roadmap)  # non-trivial: the straight motion collides
        result = make_planner("rrtconnect", simplify=True).plan(checker, start, goal, time_limit=5.0)
        if result.success and len(result.waypoints) > 2:
            found.append((start, goal, result))
    return checker, found


def test_the_same_bent_path_counts_the_same_through_a_neural_and_an_ompl_planner(bent_paths):
    """A path with several segments, accepted once as OMPL's result and once as a neural planner's claim
    (kgp.contract.query.plan_query, which every family plans through; its ends not asked again here): the same
    validation_checks, the same costs; the claim made no planning checks of its own, and nothing is counted twice."""
    from kgp.contract.query import Claim, plan_query

    checker, found = bent_paths
    for start, goal, ompl in found:
        before = checker.checks
        neural = plan_query("kg-b", checker, start, goal, 1.0, lambda query, path=ompl.waypoints: Claim(waypoints=path.copy()),
                            ends_checked=False)
        assert neural.success and np.array_equal(neural.waypoints, ompl.waypoints)
        assert neural.validation_checks == ompl.validation_checks > len(ompl.waypoints)
        assert neural.collision_checks == 0 and checker.checks - before == neural.validation_checks
        assert neural.ee_path_length_m == ompl.ee_path_length_m and neural.joint_path_length_rad == ompl.joint_path_length_rad
