"""How an oracle path becomes training targets: states at most ``step`` [rad] apart along it."""

from __future__ import annotations

import math

import numpy as np


def resample_keeping_vertices(path: np.ndarray, step: float) -> np.ndarray:
    """States along the polyline ``path`` (n, 6) [rad] with every vertex kept.

    Each segment is cut on its own into ceil(length / step) equal pieces, so every
    state and every straight motion between consecutive states lies on the path
    itself (which the oracle checked), where :func:`resample`'s chords cut the
    corners. Returns (m + 1, 6), m >= number of non-zero segments, the path's ends
    bit for bit, consecutive states at most ``step`` apart.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path.copy()
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        length = float(np.linalg.norm(b - a))
        if length <= 0:
            continue
        pieces = max(1, math.ceil(length / step - 1e-9))
        t = np.linspace(0.0, 1.0, pieces + 1)[1:, None]
        states = a + t * (b - a)
        states[-1] = b
        out.append(states)
    if len(out) == 1:
        return path[[0, -1]].copy()
    return np.concatenate(out)


def resample(path: np.ndarray, step: float) -> np.ndarray:
    """States at equal arc length along the polyline ``path`` (n, 6) [rad].

    Returns (m + 1, 6) with m = ceil(length / step) >= 1 (when the path has
    any length), first and last states equal to the path's ends, and every
    consecutive pair at most ``step`` apart (chord <= arc).
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path.copy()
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    total = cumulative[-1]
    if total <= 0:
        return path[[0, -1]].copy()
    pieces = max(1, math.ceil(total / step - 1e-9))
    s = np.linspace(0.0, total, pieces + 1)
    out = np.stack([np.interp(s, cumulative, path[:, j]) for j in range(path.shape[1])], axis=1)
    out[0], out[-1] = path[0], path[-1]
    return out


#: Target resampling by name (:attr:`kgp.train.TrainConfig.resampling`).
RESAMPLINGS = {"arc": resample, "vertices": resample_keeping_vertices}
