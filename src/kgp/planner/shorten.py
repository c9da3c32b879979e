"""Shortening a valid path without a planner: lazy states contraction and seeded shortcuts.

Both only ever replace stretches of a valid path by straight motions the checker
accepts, so the result is valid whenever the input is; both keep the exact ends.
``kg-b`` contracts and, after a repaired step, tries a few shortcuts (repaired
stretches slide along boxes: issue #11 measured their flange paths 13% longer than
the oracle's, 6% after contraction, 1.5% after 10 shortcuts; docs/results.md).
"""

from __future__ import annotations

import time

import numpy as np

from kgp.collision import CollisionChecker


def contract(checker: CollisionChecker, path: np.ndarray, deadline: float | None = None) -> np.ndarray:
    """Lazy states contraction (MPNet): from each kept waypoint jump to the farthest one it sees directly.

    Args:
        path: a valid path (N, 6) [rad].
        deadline: a ``time.perf_counter()`` value; past it the rest of the path is
            kept as it is (still valid, only less short).

    Returns:
        A valid sub-sequence of ``path`` (M, 6), M <= N, with the same ends.
    """
    path = np.asarray(path, dtype=float)
    if len(path) <= 2:
        return path
    kept = [0]
    i = 0
    last = len(path) - 1
    while i < last:
        if deadline is not None and time.perf_counter() > deadline:
            kept.extend(range(i + 1, last + 1))
            break
        j = last
        while j > i + 1 and not checker.is_motion_valid(path[i], path[j]):
            j -= 1
        kept.append(j)
        i = j
    return path[kept]


def shortcut(checker: CollisionChecker, path: np.ndarray, attempts: int, seed: int = 0,
             deadline: float | None = None) -> np.ndarray:
    """Seeded partial shortcuts: join two random points of the path straight where the checker allows.

    Each attempt draws two arc-length positions (joint-space length) on different
    segments, and replaces the stretch between them by the straight motion when that
    motion and the two cut pieces of the old segments are valid (the pieces are checked
    again because the checker samples a piece at other states than the whole segment;
    the final re-validation then sees exactly what was checked here).

    Args:
        path: a valid path (N, 6) [rad].
        attempts: how many shortcuts to try.
        seed: the draws' seed (equal inputs give equal paths).
        deadline: a ``time.perf_counter()`` value after which no attempt starts.

    Returns:
        A valid path (M, 6) with the same ends, never longer in joint space.
    """
    path = np.asarray(path, dtype=float)
    rng = np.random.default_rng(seed)
    for _ in range(attempts):
        if len(path) < 3 or (deadline is not None and time.perf_counter() > deadline):
            break
        lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
        along = np.concatenate([[0.0], np.cumsum(lengths)])
        s1, s2 = np.sort(rng.uniform(0.0, along[-1], 2))
        i1, i2 = (min(int(np.searchsorted(along, s, "right")) - 1, len(lengths) - 1) for s in (s1, s2))
        if i1 == i2 or lengths[i1] == 0.0 or lengths[i2] == 0.0:
            continue
        p1 = path[i1] + (s1 - along[i1]) / lengths[i1] * (path[i1 + 1] - path[i1])
        p2 = path[i2] + (s2 - along[i2]) / lengths[i2] * (path[i2 + 1] - path[i2])
        if checker.is_motion_valid_batch(np.stack([path[i1], p1, p2]), np.stack([p1, p2, path[i2 + 1]])).all():
            path = np.concatenate([path[: i1 + 1], [p1, p2], path[i2 + 1:]])
    return path
