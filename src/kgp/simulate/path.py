"""Moving along a joint-space path (N, 6) [rad] by max-norm arc length, and sampling it.

The max-norm (the largest joint change) measures how far the robot goes: moving ``d``
of it changes no joint by more than ``d``, so a speed in it bounds every joint's.
"""

from __future__ import annotations

import math

import numpy as np


def _lengths(path: np.ndarray) -> np.ndarray:
    """Max-norm lengths [rad] of the segments of ``path`` (N, 6); (N - 1,)."""
    return np.max(np.abs(np.diff(path, axis=0)), axis=1) if len(path) > 1 else np.zeros(0)


def advance(path: np.ndarray, distance: float) -> np.ndarray:
    """``path`` (N, 6) after moving ``distance`` [rad] of max-norm arc length from ``path[0]``.

    Returns the remaining path, its first row the new configuration; once the
    end is reached, just the end (1, 6), bit for bit. Moving ``d`` of max-norm
    arc length changes no joint by more than ``d``, corners included.
    """
    for i, length in enumerate(_lengths(path)):
        if distance < length:
            q = path[i] + (path[i + 1] - path[i]) * (distance / length)
            return np.vstack([q, path[i + 1:]])
        distance -= length
    return path[-1:].copy()


def sample_along(path: np.ndarray, step: float, until: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """States along ``path`` every ``step`` [rad] of max-norm arc length, from ``path[0]`` (excluded)
    to arc length ``until`` or the end (included); returns (states (M, 6), arc lengths (M,))."""
    lengths = _lengths(path)
    total = float(lengths.sum())
    stop = min(total, until)
    if stop <= 0:
        return np.zeros((0, path.shape[1])), np.zeros(0)
    count = max(1, math.ceil(stop / step - 1e-9))
    distances = np.linspace(0.0, stop, count + 1)[1:]
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    index = np.clip(np.searchsorted(cumulative, distances, side="right") - 1, 0, len(lengths) - 1)
    span = np.where(lengths[index] > 0, lengths[index], 1.0)
    fraction = np.clip((distances - cumulative[index]) / span, 0.0, 1.0)[:, None]
    states = path[index] + fraction * (path[index + 1] - path[index])
    if stop >= total:
        states[-1] = path[-1]
    return states, distances
