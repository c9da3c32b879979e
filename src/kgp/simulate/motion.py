"""A timed motion of the robot: its trajectory's samples, braking to rest, backing along its trail.

The values :mod:`kgp.simulate.timed` executes: a :class:`Motion` holds the samples of a
path timed by :func:`kgp.trajectory.time_parameterise` (positions and velocities at
:data:`SAMPLE_RATE_HZ` or a whole multiple of the control rate), and :func:`brake` turns
one into the stop at the acceleration limit along its current segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from kgp.trajectory import Limits, time_parameterise

#: Lowest rate [Hz] at which a timed motion is sampled (and executed states checked):
#: at pi rad/s one sample is ~0.01 rad, the checker's resolution.
SAMPLE_RATE_HZ = 300.0


@dataclass(frozen=True, eq=False)
class Motion:
    """A timed motion: samples every ``1 / rate`` s, and the polyline they lie on.

    Attributes:
        positions: (N, 6) [rad].
        velocities: (N, 6) [rad/s].
        waypoints: (W, 6) the polyline [rad]; the robot is at rest on each.
        stops: sample index of each waypoint (W,).
    """

    positions: np.ndarray
    velocities: np.ndarray
    waypoints: np.ndarray
    stops: np.ndarray

    @classmethod
    def of_path(cls, path: np.ndarray, limits: Limits, rate: float) -> Motion:
        trajectory = time_parameterise(path, limits, rate)
        return cls(trajectory.positions, trajectory.velocities, trajectory.waypoints, trajectory.waypoint_samples)

    @classmethod
    def rest(cls, q: np.ndarray) -> Motion:
        q = np.asarray(q, dtype=float).reshape(1, 6)
        return cls(q, np.zeros((1, 6)), q, np.zeros(1, dtype=int))

    def __len__(self) -> int:
        return len(self.positions)

    def then(self, other: Motion) -> Motion:
        """This motion, then ``other`` (which starts at rest where this one ends)."""
        return Motion(
            np.vstack([self.positions, other.positions[1:]]),
            np.vstack([self.velocities, other.velocities[1:]]),
            np.vstack([self.waypoints, other.waypoints[1:]]),
            np.concatenate([self.stops, other.stops[1:] + len(self) - 1]),
        )

    def segment(self, k: int) -> int:
        """Index ``j`` of the waypoint that ends the segment sample ``k`` is on (``len`` at the end)."""
        return int(np.searchsorted(self.stops, k, side="right"))

    def path_from(self, k: int) -> np.ndarray:
        """The polyline still to go from sample ``k``: (1 + waypoints left, 6)."""
        return np.vstack([self.positions[k:k + 1], self.waypoints[self.segment(k):]])


def brake(motion: Motion, k: int, limits: Limits, rate: float) -> Motion:
    """From sample ``k``, decelerate at the acceleration limit along the current segment to rest.

    Jerk-free, like the trajectories: ``s(t) = s0 + v0 t - A t^2 / 2`` on the segment's
    path parameter, ``A`` the largest deceleration the joints allow on it. The stop lies
    on the segment because the planned motion itself could still stop by its end.
    """
    q, v = motion.positions[k], motion.velocities[k]
    j = motion.segment(k)
    if not np.any(v) or j >= len(motion.waypoints):
        return Motion.rest(q)
    a, b = motion.waypoints[j - 1], motion.waypoints[j]
    d = b - a
    moving = np.abs(d) > 0
    s0 = float((q - a) @ d / (d @ d))
    v0 = float(v @ d / (d @ d))
    deceleration = float(np.min(limits.acceleration_array[moving] / np.abs(d[moving])))
    stop = v0 / deceleration
    steps = max(1, math.ceil(stop * rate - 1e-9))
    t = np.minimum(np.arange(steps + 1) / rate, stop)
    s = np.minimum(s0 + v0 * t - 0.5 * deceleration * t * t, 1.0)
    positions = a + s[:, None] * d
    positions[0] = q
    velocities = (v0 - deceleration * t)[:, None] * d
    velocities[-1] = 0.0
    return Motion(positions, velocities, np.stack([q, positions[-1]]), np.array([0, steps]))


def back_along(trail: list[np.ndarray], q_stop: np.ndarray, length: float) -> np.ndarray:
    """The way back: from ``q_stop`` along the executed polyline ``trail`` (oldest first, its
    last point the robot's position when it began to brake, on the same segment as
    ``q_stop``) for ``length`` [rad] of max-norm arc length; (M, 6). Every point of it was
    on a checked path."""
    points = [q_stop]
    left = length
    for q in reversed(trail):
        step = float(np.max(np.abs(q - points[-1])))
        if step == 0.0:
            continue
        if step >= left:
            points.append(points[-1] + (q - points[-1]) * (left / step))
            break
        points.append(q)
        left -= step
    return np.asarray(points)


def stopping_time(motion: Motion, k: int, limits: Limits) -> float:
    """Time [s] to brake to rest from sample ``k`` (0 at rest)."""
    v = np.abs(motion.velocities[k])
    return float(np.max(v / limits.acceleration_array))


@njit(cache=True)
def resolution_picks(positions: np.ndarray, resolution: float) -> np.ndarray:
    """Indices of ``positions`` (N, 6) one checker ``resolution`` [rad] of max-norm travel apart: the first,
    each one at least that far from the last kept, and the last (the look-ahead checks these)."""
    n = positions.shape[0]
    keep = np.empty(n, dtype=np.int64)
    count, last = 0, 0
    for i in range(n):
        far = count == 0 or i == n - 1
        if not far:
            for j in range(positions.shape[1]):
                if abs(positions[i, j] - positions[last, j]) >= resolution:
                    far = True
                    break
        if far:
            keep[count] = i
            count += 1
            last = i
    return keep[:count]
