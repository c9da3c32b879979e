"""Shared cases of the repair tests (a module, like standin.py): proposals the checker refuses, and
what a repair may return for them."""

from __future__ import annotations

import numpy as np

from kgp.collision import CollisionChecker


def near_misses(checker: CollisionChecker, rng: np.random.Generator, count: int, step: float = 0.3,
                clip: bool = False):
    """Valid frontiers (n, 6) and proposals a ``step`` [rad] away from them that the checker refuses
    (``clip``: proposals clamped to the joint limits, so that only collisions refuse them)."""
    frontiers, proposals = [], []
    while len(frontiers) < count:
        q = checker.robot.sample(rng)
        if not checker.is_valid(q):
            continue
        direction = rng.normal(size=6)
        p = q + step * direction / np.abs(direction).max()
        if clip:
            p = np.clip(p, checker.robot.lower_array, checker.robot.upper_array)
        if checker.is_valid(p) and checker.is_motion_valid(q, p):
            continue
        frontiers.append(q)
        proposals.append(p)
    return np.array(frontiers), np.array(proposals)


def assert_repaired_or_untouched(checker: CollisionChecker, frontiers, states, ok, proposals) -> None:
    """Every repaired state is valid and reached from its frontier; a failure returns the proposal untouched."""
    for q0, q1, good, proposal in zip(frontiers, states, ok, proposals):
        if good:
            assert checker.is_valid(q1) and checker.is_motion_valid(q0, q1)
        else:
            np.testing.assert_array_equal(q1, proposal)
