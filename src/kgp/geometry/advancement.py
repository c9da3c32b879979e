"""Certified motions: conservative advancement on the exact distances of :mod:`kgp.geometry.kernels`.

A straight motion is proved free when, from its start, each state's exact
distances divided by a bound on how fast the capsules can move give steps
that reach its end (see :func:`certified_motions` and docs/collision.md).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kgp.geometry.kernels import _box_sq, _segments_sq, capsule_segments, round_sq
from kgp.geometry.primitives import segment_segment_sq


@njit(cache=True, inline="always")
def _gap(ends, c, table, k, first) -> float:
    """Distance between capsule ``c``'s segment box and the box ``table[k, first:first + 6]`` (0 if they overlap)."""
    gap = 0.0
    for i in range(3):
        gap = max(gap, table[k, first + i] - ends[c, 3, i], ends[c, 2, i] - table[k, first + 3 + i])
    return gap


@njit(cache=True)
def _step(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, speeds, floor) -> float:
    """The largest motion parameter step [in units of t] over which no tested pair can touch, given each
    capsule's speed bound ``speeds`` (C,) [m per unit t]; -1 if some pair is within ``floor`` [m] now.

    A pair at distance ``d`` moving apart or together at most ``v`` per unit ``t`` stays apart for ``d / v``.
    Pairs whose bounding boxes alone are that far off are skipped.
    """
    best = np.inf
    for c in range(capsules.shape[0]):
        if not moving[c] or speeds[c] <= 0.0:
            continue
        radius, v = capsules[c, 6], speeds[c]
        for k in range(boxes.shape[0]):
            if (_gap(ends, c, boxes, k, 16) - radius) / v >= best:
                continue
            d = math.sqrt(_box_sq(ends, c, boxes, k)) - radius
            if d <= floor:
                return -1.0
            best = min(best, d / v)
        for k in range(human.shape[0]):
            reach = radius + human[k, 6]
            if (_gap(ends, c, human, k, 7) - reach) / v >= best:
                continue
            d = math.sqrt(segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1],
                                             ends[c, 1, 2], human[k, 0], human[k, 1], human[k, 2], human[k, 3], human[k, 4],
                                             human[k, 5])) - reach
            if d <= floor:
                return -1.0
            best = min(best, d / v)
    for p in range(pairs.shape[0]):
        c, e = pairs[p, 0], pairs[p, 1]
        v = speeds[c] + speeds[e]
        if v <= 0.0:
            continue
        d = math.sqrt(_segments_sq(ends, c, e)) - capsules[c, 6] - capsules[e, 6]
        if d <= floor:
            return -1.0
        best = min(best, d / v)
    for p in range(cylinder_pairs.shape[0]):
        y, c = cylinder_pairs[p, 0], cylinder_pairs[p, 1]
        if speeds[c] <= 0.0:
            continue
        radius = capsules[c, 6]
        if (_gap(ends, c, cylinders, y, 9) - radius) / speeds[c] >= best:
            continue
        d = math.sqrt(round_sq(ends, c, cylinders, y, -1.0)) - radius
        if d <= floor:
            return -1.0
        best = min(best, d / speeds[c])
    return best


@njit(cache=True)
def certified_motions(q0s, q1s, levers, floor, max_states, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                      cylinders, cylinder_pairs, boxes, human, links, ok, counts) -> None:
    """Straight motions proved free by conservative advancement.

    ``levers`` (C, dof): a bound on how far any point of capsule ``c`` moves per radian of joint ``j`` (its
    distance to the joint's axis, bounded along the chain); along ``q0 + t (q1 - q0)`` a capsule then moves
    at most ``sum_j levers[c, j] |q1_j - q0_j|`` per unit ``t``. From ``t = 0`` each state's exact distances
    give the step over which nothing can touch; the motion is free when the steps reach ``t = 1``. It is
    refused (not proved free) when a pair comes within ``floor`` [m] or after ``max_states`` states.
    """
    rotations = np.empty((links, 3, 3))
    translations = np.empty((links, 3))
    ends = np.empty((capsules.shape[0], 4, 3))
    speeds = np.empty(capsules.shape[0])
    dof = q0s.shape[1]
    q = np.empty((1, dof))
    for m in range(q0s.shape[0]):
        for c in range(capsules.shape[0]):
            v = 0.0
            for j in range(dof):
                v += levers[c, j] * abs(q1s[m, j] - q0s[m, j])
            speeds[c] = v
        t = 0.0
        ok[m] = False
        counts[m] = 0
        while counts[m] < max_states:
            for j in range(dof):
                q[0, j] = q0s[m, j] + t * (q1s[m, j] - q0s[m, j])
            counts[m] += 1
            capsule_segments(q, 0, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends)
            step = _step(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, speeds, floor)
            if step < 0.0:
                break
            t += step
            if t >= 1.0:
                ok[m] = True
                break
