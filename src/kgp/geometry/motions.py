"""Whole motions (numba): the states of straight joint-space motions checked coarse to fine, up to the
first collision, on the packed arrays of a :class:`~kgp.geometry.scene.Scene` (:mod:`kgp.geometry.kernels`
describes them), many motions per call or one (OMPL's motion validator asks one at a time).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from kgp.geometry.kernels import capsule_segments, free_at


@njit(cache=True)
def _motion_range(q0s, q1s, steps, orders, offsets, first, last, joints_int, joints, base, capsules, capsule_link,
                  moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts) -> None:
    rotations = np.empty((links, 3, 3))
    translations = np.empty((links, 3))
    ends = np.empty((capsules.shape[0], 4, 3))
    dof = q0s.shape[1]
    q = np.empty((1, dof))
    for m in range(first, last):
        n = steps[m]
        step = 1.0 / n  # as numpy.linspace(0, 1, n + 1) computes its samples
        ok[m] = True
        counts[m] = 0
        for position in range(offsets[m], offsets[m + 1]):
            index = orders[position]
            if index == n:
                for j in range(dof):
                    q[0, j] = q1s[m, j]
            else:
                t = index * step
                for j in range(dof):
                    q[0, j] = q0s[m, j] + t * (q1s[m, j] - q0s[m, j])
            counts[m] += 1
            capsule_segments(q, 0, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends)
            if not free_at(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad):
                ok[m] = False
                break


@njit(cache=True)
def motions_serial(q0s, q1s, steps, orders, offsets, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                   cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts) -> None:
    """Straight motions ``q0s[m] -> q1s[m]`` in ``steps[m]`` steps; the states of motion ``m`` are checked in
    the order ``orders[offsets[m]:offsets[m + 1]]`` (step indices, coarse to fine) up to the first
    collision. ``ok[m]``: all checked states are free; ``counts[m]``: states checked."""
    _motion_range(q0s, q1s, steps, orders, offsets, 0, q0s.shape[0], joints_int, joints, base, capsules, capsule_link,
                  moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts)


@njit(cache=True)
def order_into(n, order, lows, highs) -> None:
    """Step indices 1..n of an n-step motion, coarse to fine, into ``order[:n]``: n (the end), then the
    midpoints of the intervals level by level ((0 + n) // 2, then the two halves' midpoints, ...).
    ``lows`` / ``highs``: scratch for a FIFO of intervals, (2 n + 1,) at least (2 n - 1 ever enter it)."""
    order[0] = n
    count = 1
    lows[0], highs[0] = 0, n
    head, tail = 0, 1
    while head < tail:
        lo, hi = lows[head], highs[head]
        head += 1
        if hi - lo < 2:
            continue
        mid = (lo + hi) // 2
        order[count] = mid
        count += 1
        lows[tail], highs[tail] = lo, mid
        lows[tail + 1], highs[tail + 1] = mid, hi
        tail += 2


@njit(cache=True)
def bisection_order(n):
    """:func:`order_into` as a new (n,) int64 array: the same order as
    :func:`kgp.collision._bisection_order`, without its table."""
    order = np.empty(n, dtype=np.int64)
    order_into(n, order, np.empty(2 * n + 1, dtype=np.int64), np.empty(2 * n + 1, dtype=np.int64))
    return order


@njit(cache=True)
def motion_one(q0, q1, limits, resolution, joints_int, joints, base, capsules, capsule_link, moving, pairs,
               cylinders, cylinder_pairs, boxes, human, pad, links) -> int:
    """One straight motion ``q0 -> q1`` (dof,) as :meth:`kgp.collision.CollisionChecker.is_motion_valid` checks
    it, limits (``limits`` (2, dof): lower, upper) and step count included, in one call (OMPL's motion
    validator asks for one motion at a time): 0 if an end is outside the limits, else the number of
    states checked, negative if the motion is in collision."""
    dof = q0.shape[0]
    largest = 0.0
    for j in range(dof):
        a, b = q0[j], q1[j]
        if not (limits[0, j] <= a <= limits[1, j] and limits[0, j] <= b <= limits[1, j]):  # NaN fails too
            return 0
        largest = max(largest, abs(b - a))
    n = max(1, math.ceil(largest / resolution - 1e-9))  # kgp.collision.motion_steps, in the same arithmetic
    steps = np.full(1, n, dtype=np.int64)
    offsets = np.zeros(2, dtype=np.int64)
    offsets[1] = n
    ok = np.empty(1, dtype=np.bool_)
    counts = np.empty(1, dtype=np.int64)
    _motion_range(q0.reshape(1, dof), q1.reshape(1, dof), steps, bisection_order(n), offsets, 0, 1, joints_int, joints,
                  base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts)
    return counts[0] if ok[0] else -counts[0]


@njit(cache=True, parallel=True)
def motion_one_alone(q0, q1, limits, resolution, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                     cylinders, cylinder_pairs, boxes, human, pad, links) -> int:
    """:func:`motion_one` as a one-task parallel loop, for a thread whose numba thread count is 1: the same
    answer, faster per state (see :func:`kgp.geometry.scene._alone`)."""
    total = 0
    for _ in prange(1):
        total += motion_one(q0, q1, limits, resolution, joints_int, joints, base, capsules, capsule_link, moving,
                            pairs, cylinders, cylinder_pairs, boxes, human, pad, links)
    return total


@njit(cache=True, parallel=True)
def motions_parallel(q0s, q1s, steps, orders, offsets, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                     cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts) -> None:
    """:func:`motions_serial` with the motions split over numba's threads (one motion per task); with one
    thread (:func:`kgp.geometry.scene._alone`) the serial work, faster per state than :func:`motions_serial`."""
    for m in prange(q0s.shape[0]):
        _motion_range(q0s, q1s, steps, orders, offsets, m, m + 1, joints_int, joints, base, capsules, capsule_link,
                      moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts)
