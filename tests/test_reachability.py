"""The roadmap separates the table-mounted arm's unreachable islands from the main space."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.planner.registry import make_planner
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace


@pytest.fixture(scope="module")
def roadmap():
    from kgp.collision import CollisionChecker

    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws01.yaml"))
    yield Roadmap(checker, RoadmapConfig(nodes=600, neighbours=8, seed=3))
    checker.close()


def test_main_component_is_most_of_the_free_space(roadmap):
    assert roadmap.main_share > 0.8
    # the islands are the "upper arm below the shoulder, far side" configurations
    others = roadmap.nodes[roadmap.labels != roadmap.main]
    assert len(others) > 0 and np.mean(others[:, 1] > np.pi / 2) > 0.9


def test_reachable_is_deterministic_and_rejects_invalid(roadmap):
    again = Roadmap(roadmap.checker, roadmap.config)
    np.testing.assert_array_equal(again.nodes, roadmap.nodes)
    np.testing.assert_array_equal(again.labels == again.main, roadmap.labels == roadmap.main)
    assert not roadmap.reachable([np.pi, 0.2, 0.0, 0.0, 0.0, 0.0])  # arm dipped into the table


def test_pairs_across_components_have_no_path_and_pairs_inside_do(roadmap):
    """RRTConnect (2 s) connects reachable pairs and never an island to the main component."""
    rrt = make_planner("rrtconnect")
    main = roadmap.nodes[roadmap.labels == roadmap.main]
    island = roadmap.nodes[roadmap.labels != roadmap.main]
    rng = np.random.default_rng(0)
    for _ in range(3):
        a, b = main[rng.choice(len(main), 2, replace=False)]
        assert rrt.plan(roadmap.checker, a, b, time_limit=5.0).success
    result = rrt.plan(roadmap.checker, main[0], island[0], time_limit=1.0)
    assert not result.success
