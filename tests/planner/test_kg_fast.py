"""kg-b-fast: kg-b's query loop compiled takes kg-b's steps, and keeps every planner's contract (seeded, real scenes)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.contract.result import validate_path
from kgp.human import read_motion_csv
from kgp.planner.models import resolve_model
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace


@pytest.fixture(scope="module")
def cell():
    workspace = load_workspace(SHIPPED / "train" / "ws05.yaml")
    checker = CollisionChecker(workspace)
    roadmap = Roadmap(checker, RoadmapConfig(nodes=400, seed=5))
    rng = np.random.default_rng(250)
    queries = [random_query(checker, rng, roadmap=roadmap) for _ in range(10)]
    reference = CollisionChecker(workspace, backend="pybullet")
    yield checker, reference, queries
    checker.close()
    reference.close()


def _same_steps(checker, queries, model, **options):
    """kg-b and kg-b-fast, contraction only (no random draws), on every query: the same outcome, steps and path."""
    python = make_planner("kg-b", model=model, shorten="contract", **options)
    compiled = make_planner("kg-b-fast", model=model, shorten="contract", **options)
    results = []
    for a, b in queries:
        expected, got = (p.plan(checker, a, b, time_limit=5.0, seed=1) for p in (python, compiled))
        assert (got.status, got.reason, got.network_calls, got.repair_rounds) == (
            expected.status, expected.reason, expected.network_calls, expected.repair_rounds)
        np.testing.assert_allclose(got.waypoints, expected.waypoints, rtol=0, atol=1e-12)
        results.append(got)
    return results


@pytest.mark.parametrize("options", [{}, {"targets": "frontier", "keep_branch": True, "retarget_after": 2}])
def test_compiled_loop_takes_the_python_loops_steps(cell, options):
    """Property (seeded): the same predictions, feasibility answers, repairs and connection, so the same path."""
    checker, _, queries = cell
    results = _same_steps(checker, queries, resolve_model("kg-static", "ur5e"), **options)
    assert sum(r.repair_rounds for r in results) > 0  # the repair ran, not only clean steps
    assert any(r.success for r in results)


def test_compiled_loop_with_the_workers_arm():
    """The arm's nodes in the forward pass and its capsules in the repair's penalty, at the view's pose."""
    checker = CollisionChecker(load_workspace(SHIPPED / "dynamic" / "ws01-worker.yaml"))
    try:
        motion = read_motion_csv(checker.workspace.human.motion)
        rng = np.random.default_rng(7)
        for t in np.linspace(motion.start, motion.end, 2):
            view = checker.with_human(motion.at(t))
            _same_steps(view, [random_query(view, rng) for _ in range(3)], resolve_model("kg-dynamic", "ur5e"), max_steps=25)
    finally:
        checker.close()


def test_paths_are_valid_by_the_reference_checker_exact_at_the_ends_and_seeded(cell):
    checker, reference, queries = cell
    planner = make_planner("kg-b-fast", model=resolve_model(None, "ur5e"))
    solved = 0
    for seed, (a, b) in enumerate(queries):
        result = planner.plan(checker, a, b, time_limit=5.0, seed=seed)
        again = planner.plan(checker, a, b, time_limit=5.0, seed=seed)
        assert result.planner == "kg-b-fast" and result.status == again.status
        if result.success:
            solved += 1
            assert np.array_equal(result.waypoints, again.waypoints)
            assert np.array_equal(result.waypoints[0], a) and np.array_equal(result.waypoints[-1], b)
            assert validate_path(reference, result.waypoints, a, b) == ""
    assert solved >= len(queries) // 2


def test_the_pybullet_backend_runs_the_python_loop(cell):
    _, reference, queries = cell
    model = resolve_model("kg-static", "ur5e")
    for a, b in queries[:3]:
        expected = make_planner("kg-b", model=model).plan(reference, a, b, time_limit=5.0, seed=3)
        got = make_planner("kg-b-fast", model=model).plan(reference, a, b, time_limit=5.0, seed=3)
        assert got.status == expected.status and got.network_calls == expected.network_calls
        np.testing.assert_array_equal(got.waypoints, expected.waypoints)
