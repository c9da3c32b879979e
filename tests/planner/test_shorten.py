"""Shortening keeps a path valid and its ends exact, and never makes it longer."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.planner.kg import KGOptions
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.planner.shorten import contract, shortcut
from kgp.robot.metrics import densify, joint_path_length
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace
from standin import StepToward


@pytest.fixture(scope="module")
def raw_paths():
    """Seeded RRT paths (unsimplified, densified to many waypoints) in a cluttered shipped workspace."""
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws06.yaml"))
    roadmap = Roadmap(checker, RoadmapConfig(nodes=500, seed=6))
    rng = np.random.default_rng(66)
    paths = []
    rrt = make_planner("rrt", simplify=False)
    while len(paths) < 6:
        start, goal = random_query(checker, rng, roadmap=roadmap)
        result = rrt.plan(checker, start, goal, time_limit=2.0)
        if result.success:
            paths.append(densify(result.waypoints, 0.3))
    yield checker, paths
    checker.close()


def test_shortcuts_keep_the_path_valid_exact_and_no_longer(raw_paths):
    checker, paths = raw_paths
    for seed, path in enumerate(paths):
        short = shortcut(checker, path, attempts=30, seed=seed)
        assert checker.first_invalid_segment(short) is None
        assert np.array_equal(short[0], path[0]) and np.array_equal(short[-1], path[-1])
        assert joint_path_length(short) <= joint_path_length(path) + 1e-12
        np.testing.assert_array_equal(short, shortcut(checker, path, attempts=30, seed=seed))  # seeded
    gained = [joint_path_length(shortcut(checker, p, 30, seed=1)) / joint_path_length(p) for p in paths]
    assert np.mean(gained) < 0.95  # RRT's zigzags do get shorter


def test_past_the_deadline_nothing_changes(raw_paths):
    checker, paths = raw_paths
    for path in paths:
        np.testing.assert_array_equal(shortcut(checker, path, attempts=30, deadline=0.0), path)
        np.testing.assert_array_equal(contract(checker, path, deadline=0.0), path)
        np.testing.assert_array_equal(shortcut(checker, path, attempts=0), path)


def test_kg_b_shortens_only_as_told(raw_paths):
    """A predictor that walks into boxes needs repairs: kg-b's shortcut mode returns paths no longer
    than contraction's, which are no longer than the unshortened ones; kg-b-paper never shortens."""
    checker, paths = raw_paths
    model = StepToward(0.3)
    lengths = {mode: [] for mode in ("none", "contract", "shortcut")}
    for path in paths:
        start, goal = path[0], path[-1]
        results = {mode: make_planner("kg-b", model=model, shorten=mode).plan(checker, start, goal, time_limit=5.0, seed=3)
                   for mode in lengths}
        if not all(r.success for r in results.values()):
            continue
        for mode, r in results.items():
            lengths[mode].append(joint_path_length(r.waypoints))
    assert lengths["none"], "StepToward should solve some of these with repair"
    assert np.all(np.array(lengths["contract"]) <= np.array(lengths["none"]) + 1e-12)
    assert np.all(np.array(lengths["shortcut"]) <= np.array(lengths["contract"]) + 1e-12)
    assert make_planner("kg-b-paper", model=model).options.shorten == "none"
    assert make_planner("kg-b-lsc", model=model).options.shorten == "contract"


@pytest.mark.parametrize("bad", [{"shorten": "smooth"}, {"shortcut_attempts": -1}])
def test_shortening_options_are_validated(bad):
    from kgp.errors import InputError

    with pytest.raises(InputError):
        KGOptions(**bad)
