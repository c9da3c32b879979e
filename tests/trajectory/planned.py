"""Seeded planned paths for the trajectory tests: real RRTConnect plans, validated by kgp."""

from __future__ import annotations

from functools import cache

import numpy as np

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.world.workspace import load_workspace

WS01 = SHIPPED / "train" / "ws01.yaml"


@cache
def planned_paths(count: int = 4, seed: int = 7) -> tuple[np.ndarray, ...]:
    """``count`` solved, re-validated paths (W, 6) [rad] in the shipped ws01."""
    rng = np.random.default_rng(seed)
    planner = make_planner("rrtconnect")
    paths = []
    with CollisionChecker(load_workspace(WS01)) as checker:
        while len(paths) < count:
            start, goal = random_query(checker, rng)
            result = planner.plan(checker, start, goal, time_limit=2.0, seed=int(rng.integers(2**31)))
            if result.success:
                paths.append(result.waypoints)
    return tuple(paths)
