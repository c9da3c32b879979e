"""Random planning queries for ``kgp plan --start random`` and fresh benchmark problems."""

from __future__ import annotations

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.sampling.reachability import Roadmap, RoadmapConfig


def random_query(checker: CollisionChecker, rng: np.random.Generator, start=None, goal=None,
                 allow_trivial: bool = False, roadmap: Roadmap | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A valid, non-trivial start/goal pair [rad] in the reachable free space.

    ``start`` or ``goal``, if given, is kept and only its partner is drawn.
    Drawn configurations must connect to the largest component of the free
    space (see :mod:`kgp.sampling.reachability`); pass ``roadmap`` to reuse one.
    """
    roadmap = roadmap or Roadmap(checker, RoadmapConfig(nodes=600, seed=int(rng.integers(2**31))))
    for _ in range(100_000):
        a = start if start is not None else checker.robot.sample(rng)
        b = goal if goal is not None else checker.robot.sample(rng)
        drawn = [q for q, given in ((a, start), (b, goal)) if given is None]
        if all(roadmap.reachable(q, checker) for q in drawn) and (allow_trivial or not checker.is_motion_valid(a, b)):
            return a, b
    raise InputError(f"{checker.workspace.name}: no reachable, non-trivial query in 100000 draws; the workspace leaves the "
                     "robot too little free space (check its boxes), or give the start and goal")
