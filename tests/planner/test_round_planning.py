"""Every planner among cylinders and spheres (the shipped network sees them through Workspace.corners()):
a returned path hits both ends and is valid, re-checked densely by both collision backends."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.planner.models import resolve_model
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner, needs_model, planner_names
from kgp.robot.metrics import densify
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from round_workspace import round_workspace


@pytest.fixture(scope="module")
def round_scene():
    workspace = round_workspace()
    checker = CollisionChecker(workspace)
    reference = CollisionChecker(workspace, backend="pybullet")
    roadmap = Roadmap(checker, RoadmapConfig(nodes=400, seed=3))
    rng = np.random.default_rng(77)
    queries = [random_query(checker, rng, roadmap=roadmap) for _ in range(4)]
    yield checker, reference, queries
    checker.close()
    reference.close()


@pytest.mark.parametrize("name", planner_names())
def test_every_planner_returns_valid_paths_among_cylinders_and_spheres(round_scene, name):
    checker, reference, queries = round_scene
    planner = make_planner(name, model=resolve_model(None, "ur5e") if needs_model(name) else None)
    results = [planner.plan(checker, a, b, time_limit=0.5, seed=i) for i, (a, b) in enumerate(queries)]
    for (a, b), result in zip(queries, results):
        if result.success:
            path = result.waypoints
            assert np.array_equal(path[0], a) and np.array_equal(path[-1], b)
            dense = densify(path, checker.resolution)
            assert checker.is_valid_batch(dense).all()
            # pybullet may differ only within its 1 mm margin: the fast checker's clearance there is under 1.1 mm
            refused = dense[~reference.is_valid_batch(dense)]
            scene = checker._backend.scene  # the exact clearance of the states pybullet refuses
            assert all(scene.clearance(q) < 0.0011 for q in refused)
        else:
            assert len(result.waypoints) == 0 and result.reason
    if name in ("kg-hybrid", "rrtconnect"):
        assert all(r.success for r in results)
