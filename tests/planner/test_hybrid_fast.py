"""kg-hybrid-fast: kg-b-fast's compiled search, then rrtconnect-fast for the gap (seeded, real scenes): it solves
every query kg-b-fast solves with kg-b-fast's path, closes the gaps kg-b-fast leaves with paths the reference
checker accepts, and is kg-hybrid on a checker without kernels."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.contract.result import validate_path
from kgp.planner.models import resolve_model
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace


@pytest.fixture(scope="module")
def cell():
    workspace = load_workspace(SHIPPED / "unseen" / "b.yaml")
    checker = CollisionChecker(workspace)
    roadmap = Roadmap(checker, RoadmapConfig(nodes=400, seed=3))
    rng = np.random.default_rng(77)
    queries = [random_query(checker, rng, roadmap=roadmap) for _ in range(24)]
    reference = CollisionChecker(workspace, backend="pybullet")
    yield checker, reference, queries
    checker.close()
    reference.close()


def test_it_closes_the_gaps_kg_b_fast_leaves_with_valid_paths(cell):
    checker, reference, queries = cell
    model = resolve_model("kg-static", "ur5e")
    hybrid = make_planner("kg-hybrid-fast", model=model)
    neural = make_planner("kg-b-fast", model=model, max_steps=50, repair_budget=10, keep_branch=True, retreat=0.0)
    gaps = 0
    for i, (a, b) in enumerate(queries):
        got = hybrid.plan(checker, a, b, time_limit=1.0, seed=i)
        alone = neural.plan(checker, a, b, time_limit=1.0, seed=i)
        assert got.success, (i, got.status, got.reason)
        assert validate_path(reference, got.waypoints, a, b) == ""  # the reference backend accepts it
        np.testing.assert_allclose(got.waypoints[[0, -1]], np.stack([a, b]), atol=1e-12)
        if alone.success:
            np.testing.assert_allclose(got.waypoints, alone.waypoints, atol=1e-12)  # the same search, the same path
        else:
            gaps += 1
    assert gaps >= 1  # some query needed the gap (the seeded queries include hard ones)


def test_without_kernels_it_is_kg_hybrid(cell):
    _, reference, queries = cell
    model = resolve_model("kg-static", "ur5e")
    a, b = queries[0]
    got = make_planner("kg-hybrid-fast", model=model).plan(reference, a, b, time_limit=2.0, seed=0)
    expected = make_planner("kg-hybrid", model=model).plan(reference, a, b, time_limit=2.0, seed=0)
    assert got.status == expected.status and got.planner == "kg-hybrid-fast"
    np.testing.assert_allclose(got.waypoints, expected.waypoints, atol=1e-12)
