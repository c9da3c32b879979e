"""Every planner, on many seeded random queries: a returned path never collides
or misses its ends; failures are reported, never passed off as paths."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.planner.kg import KGOptions
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner, planner_names
from kgp.planner.shorten import contract
from kgp.robot.metrics import densify
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace
from standin import StepToward


@pytest.fixture(scope="module")
def scene():
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws02.yaml"))
    roadmap = Roadmap(checker, RoadmapConfig(nodes=500, seed=1))
    rng = np.random.default_rng(2024)
    queries = [random_query(checker, rng, roadmap=roadmap) for _ in range(12)]
    yield checker, queries
    checker.close()


def assert_valid_path(checker, path, start, goal):
    assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
    dense = densify(path, checker.resolution)
    assert checker.is_valid_batch(dense).all()


@pytest.mark.parametrize("name", ["kg-a", "kg-b", "kg-b-lsc", "kg-hybrid", "kg-a-paper", "kg-b-paper", "rrt", "rrtconnect"])
def test_returned_paths_are_valid_and_hit_both_ends(scene, name):
    checker, queries = scene
    planner = make_planner(name, model=StepToward())
    results = [planner.plan(checker, a, b, time_limit=1.0) for a, b in queries]
    for (a, b), result in zip(queries, results):
        assert result.planner == name
        if result.success:
            assert_valid_path(checker, result.waypoints, a, b)
            assert result.ee_path_length_m > 0 and result.joint_path_length_rad > 0
        else:
            assert len(result.waypoints) == 0 and result.reason
        assert result.collision_checks > 0 and result.planning_time_s > 0
    if name in ("kg-hybrid", "rrtconnect"):
        assert sum(r.success for r in results) >= 11  # repair / RRTConnect solve nearly all


def test_kg_b_paper_fails_on_the_first_infeasible_prediction(scene):
    """Algorithm 1 as written returns the empty set as soon as a prediction is infeasible."""
    checker, queries = scene
    results = [make_planner("kg-b-paper", model=StepToward(0.6)).plan(checker, a, b) for a, b in queries]
    failed = [r for r in results if not r.success]
    assert failed and all("infeasible prediction" in r.reason or "budget" in r.reason for r in failed)
    assert all(r.repair_rounds == 0 for r in results)


@pytest.mark.parametrize("options", [{"keep_branch": True}, {"retarget_after": 2}, {"repair": False, "max_steps": 20},
                                     {"gauss_newton": False, "repair_step_rad": 0.01, "repair_steps": 40}])
def test_kg_b_options_still_return_only_valid_paths(scene, options):
    checker, queries = scene
    planner = make_planner("kg-b", model=StepToward(0.6), **options)
    results = [planner.plan(checker, a, b, time_limit=1.0) for a, b in queries]
    for (a, b), result in zip(queries, results):
        if result.success:
            assert_valid_path(checker, result.waypoints, a, b)
    rounds = sum(r.repair_rounds for r in results)
    assert rounds == 0 if options.get("repair") is False else rounds > 0  # a predictor that walks into boxes


def test_bidirectional_calls_the_network_once_per_iteration(scene):
    checker, queries = scene
    model = StepToward()
    result = make_planner("kg-b", model=model).plan(checker, *queries[0])
    assert model.calls == result.network_calls


def test_hybrid_marks_repaired_stretches(scene):
    checker, queries = scene
    results = [make_planner("kg-hybrid", model=StepToward(0.6)).plan(checker, a, b) for a, b in queries]
    repaired = [r for r in results if r.repaired]
    assert repaired  # a predictor that walks into boxes needs repairs
    for result in repaired:
        for i, j in result.repaired:
            assert 0 <= i < j < len(result.waypoints)


def test_contraction_keeps_validity_and_ends(scene, rng):
    checker, queries = scene
    for a, b in queries[:4]:
        raw = make_planner("rrt").plan(checker, a, b, time_limit=1.0)
        if not raw.success:
            continue
        dense = densify(raw.waypoints, 0.2)
        short = contract(checker, dense)
        assert len(short) <= len(dense)
        assert_valid_path(checker, short, a, b)


def test_trivial_query_is_the_straight_motion(scene):
    checker, queries = scene
    a = queries[0][0]
    b = a + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    for name in ("kg-a", "kg-b", "kg-hybrid"):
        result = make_planner(name, model=StepToward()).plan(checker, a, b)
        assert result.success and len(result.waypoints) == 2 and result.network_calls == 0


def test_registry():
    assert {"kg-a", "kg-b", "kg-hybrid", "kg-a-paper", "kg-b-paper", "rrt", "rrtstar", "bfmt"} <= set(planner_names())
    with pytest.raises(Exception, match="needs a model"):
        make_planner("kg-b")
    with pytest.raises(Exception, match="unknown planner"):
        make_planner("astar")
    with pytest.raises(Exception, match="targets must be"):
        KGOptions(targets="sideways")


def test_contraction_past_its_deadline_keeps_the_path(scene):
    checker, queries = scene
    raw = make_planner("rrtconnect").plan(checker, *queries[0], time_limit=1.0)
    dense = densify(raw.waypoints, 0.2)
    np.testing.assert_array_equal(contract(checker, dense, deadline=0.0), dense)
