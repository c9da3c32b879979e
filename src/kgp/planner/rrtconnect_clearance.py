"""How far a motion can go from one of its states before anything can touch (numba): the distances that let
:func:`kgp.planner.rrtconnect_kernel.swept` prove stretches of a motion free.

At a state (the capsules' world segments ``ends``, :func:`kgp.geometry.kernels.capsule_segments`), every tested
pair ``p`` is ``d_p`` [m] apart and can close in by at most ``rate_p`` [m] per step index of the motion (the
levers of :mod:`kgp.planner.rrtconnect_bounds` times the joints' steps); the states within ``k`` step indices are
then free for every ``k`` with ``k rate_p + 1e-9 < d_p`` for all pairs (1e-9 m for rounding). The pairs are
tested in the arithmetic of :func:`kgp.geometry.kernels.free_at` (squared distances against squared reaches), each
behind its bounding-box test grown by the best ``k`` found so far, so far pairs cost a box test and a pair that
already allows the whole stretch costs nothing more.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kgp.geometry.kernels import BALL, _capsules_overlap, _overlap, capsule_segments, round_sq
from kgp.geometry.primitives import _cylinder_terms, segment_box_sq, segment_segment_sq
from kgp.planner.rrtconnect_rates import pair_speed, state_speeds

#: Rounding allowance [m] added to every reach (as :func:`kgp.planner.rrtconnect_kernel` has always added).
SLACK = 1e-9


@njit(cache=True, inline="always")
def _fewer(sq, base, rate, best) -> int:
    """The largest ``k <= best`` with ``sq > (base + k rate)^2`` (``base``: the pair's reach at the state, slack
    included), -1 if none (not even the state itself is clear by the slack)."""
    if sq <= base * base:
        return -1
    if rate <= 0.0:
        return best
    k = min(best, int((math.sqrt(sq) - base) / rate))
    while k >= 0 and sq <= (base + k * rate) * (base + k * rate):
        k -= 1
    return k


@njit(cache=True, inline="always")
def clear_steps(work, need, scene, levers, relative, grown, spread) -> int:
    """The most step indices ``k <= need`` around the state in ``work`` ((rotations, translations, ends (C, 4, 3)) of
    :func:`kgp.geometry.kernels.capsule_segments`) within which every state is free (module docstring); -1 when the
    state itself is not clear by the slack (the caller then checks it exactly). Rates: the motion's
    (:func:`kgp.planner.rrtconnect_rates.motion_rates` into ``grown`` and ``spread``), each lowered to the state's
    (:mod:`kgp.planner.rrtconnect_rates`: each point's distance from each axis at this state) for the capsules
    against the shapes and, once a self or round-shape pair is within the chain's reach, for that pair; a pair
    with a negative rate no motion can bring into contact (skipped). Inlined into :func:`~kgp.planner.rrtconnect_kernel.swept`."""
    rotations, translations, ends = work
    joints_int, joints, _, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, _ = scene
    state_speeds(rotations, translations, ends, joints_int, joints, capsule_link, levers, grown, spread)
    best = need
    for p in range(pairs.shape[0]):
        chain = spread[1, p]
        if chain < 0.0:  # a pair no motion can bring into contact (kgp.planner.rrtconnect_bounds.NEVER)
            continue
        c, d = pairs[p, 0], pairs[p, 1]
        base = capsules[c, 6] + capsules[d, 6] + SLACK
        if not _capsules_overlap(ends, c, d, base + best * chain):
            continue
        rate = chain
        if chain > 0.0:
            rate = min(chain, pair_speed(p, c, d, best, relative, levers, grown, spread))
        reach = base + best * rate
        if _capsules_overlap(ends, c, d, reach):
            sq = segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1],
                                    ends[c, 1, 2], ends[d, 0, 0], ends[d, 0, 1], ends[d, 0, 2], ends[d, 1, 0],
                                    ends[d, 1, 1], ends[d, 1, 2])
            if sq <= reach * reach:
                best = _fewer(sq, base, rate, best)
                if best < 0:
                    return -1
    count = pairs.shape[0]
    for p in range(cylinder_pairs.shape[0]):
        chain = spread[1, count + p]
        if chain < 0.0:
            continue
        y, c = cylinder_pairs[p, 0], cylinder_pairs[p, 1]
        base = capsules[c, 6] + pad + SLACK
        if not _overlap(ends, c, base + best * chain, cylinders, y, 9):
            continue
        rate = chain
        if chain > 0.0:
            rate = min(chain, pair_speed(count + p, c, -1, best, relative, levers, grown, spread))
        radius = base + best * rate
        if _overlap(ends, c, radius, cylinders, y, 9):
            if cylinders[y, 15] == BALL:
                sq = round_sq(ends, c, cylinders, y, base * base, radius * radius)
                if sq <= radius * radius:
                    best = _fewer(sq, base, rate, best)
            else:
                best = _cylinder_steps(ends, c, cylinders, y, base, rate, best)
            if best < 0:
                return -1
    for c in range(capsules.shape[0]):
        if moving[c]:
            rate = grown[c, 9]
            if rate > 0.0:
                rate = min(rate, grown[c, 8] + grown[c, 10] * best)  # for every k <= best, as best only falls
            best = _against_boxes(ends, c, capsules, boxes, human, pad, rate, best)
            if best < 0:
                return -1
    return best


@njit(cache=True, inline="always")
def _against_boxes(ends, c, capsules, boxes, human, pad, rate, best) -> int:
    """:func:`clear_steps` for capsule ``c`` against the boxes and the worker's arm (``rate``: its motion per step)."""
    a0, a1, a2, b0, b1, b2 = ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2]
    base = capsules[c, 6] + pad + SLACK
    for k in range(boxes.shape[0]):
        radius = base + best * rate
        if not (ends[c, 2, 0] - radius <= boxes[k, 19] and ends[c, 3, 0] + radius >= boxes[k, 16]
                and ends[c, 2, 1] - radius <= boxes[k, 20] and ends[c, 3, 1] + radius >= boxes[k, 17]
                and ends[c, 2, 2] - radius <= boxes[k, 21] and ends[c, 3, 2] + radius >= boxes[k, 18]):
            continue
        # the segment in the box's frame, as kgp.geometry.kernels._box_hit_at computes it
        x, y, z = a0 - boxes[k, 0], a1 - boxes[k, 1], a2 - boxes[k, 2]
        u0, u1, u2 = (boxes[k, 3] * x + boxes[k, 6] * y + boxes[k, 9] * z, boxes[k, 4] * x + boxes[k, 7] * y + boxes[k, 10] * z,
                      boxes[k, 5] * x + boxes[k, 8] * y + boxes[k, 11] * z)
        x, y, z = b0 - boxes[k, 0], b1 - boxes[k, 1], b2 - boxes[k, 2]
        v0, v1, v2 = (boxes[k, 3] * x + boxes[k, 6] * y + boxes[k, 9] * z, boxes[k, 4] * x + boxes[k, 7] * y + boxes[k, 10] * z,
                      boxes[k, 5] * x + boxes[k, 8] * y + boxes[k, 11] * z)
        h0, h1, h2 = boxes[k, 12], boxes[k, 13], boxes[k, 14]
        if ((u0 > h0 + radius and v0 > h0 + radius) or (u0 < -h0 - radius and v0 < -h0 - radius)
                or (u1 > h1 + radius and v1 > h1 + radius) or (u1 < -h1 - radius and v1 < -h1 - radius)
                or (u2 > h2 + radius and v2 > h2 + radius) or (u2 < -h2 - radius and v2 < -h2 - radius)):
            continue  # both ends beyond one face plane by more than the reach
        sq = segment_box_sq(u0, u1, u2, v0, v1, v2, h0, h1, h2)
        if sq <= radius * radius:
            best = _fewer(sq, base, rate, best)
            if best < 0:
                return -1
    for k in range(human.shape[0]):
        base_arm = capsules[c, 6] + human[k, 6] + SLACK
        reach = base_arm + best * rate
        if (ends[c, 2, 0] - reach <= human[k, 10] and ends[c, 3, 0] + reach >= human[k, 7]
                and ends[c, 2, 1] - reach <= human[k, 11] and ends[c, 3, 1] + reach >= human[k, 8]
                and ends[c, 2, 2] - reach <= human[k, 12] and ends[c, 3, 2] + reach >= human[k, 9]):
            sq = segment_segment_sq(a0, a1, a2, b0, b1, b2, human[k, 0], human[k, 1], human[k, 2], human[k, 3],
                                    human[k, 4], human[k, 5])
            if sq <= reach * reach:
                best = _fewer(sq, base_arm, rate, best)
                if best < 0:
                    return -1
    return best


@njit(cache=True, inline="always")
def _steps_of(sq, base, rate, best) -> int:
    """:func:`_fewer` for a squared distance ``sq`` that may lie beyond the reach ``base + best rate`` (then ``best``)."""
    reach = base + best * rate
    return best if sq > reach * reach else _fewer(sq, base, rate, best)


@njit(cache=True)
def _cylinder_steps(ends, c, cylinders, y, base, rate, best) -> int:
    """``_steps_of(round_sq(...), base, rate, best)`` for capsule ``c`` and the solid cylinder ``y`` without the exact
    distance: :func:`kgp.geometry.primitives.segment_cylinder_sq`'s bisection, stopped as soon as its proved lower bound
    (where the bracket's tangents cross) allows the steps the least value seen allows. The steps only fall as the
    least value falls, and the exact minimum lies between the bound and that value, so the answer is the one the
    exact minimum gives; a value within ``base`` (the state not clear by the slack) gives -1 at once, as the
    exact search's ``enough`` does."""
    radius, half = cylinders[y, 7], cylinders[y, 6]
    ax, ay, az = cylinders[y, 3], cylinders[y, 4], cylinders[y, 5]
    ux, uy, uz = ends[c, 0, 0] - cylinders[y, 0], ends[c, 0, 1] - cylinders[y, 1], ends[c, 0, 2] - cylinders[y, 2]
    dx, dy, dz = ends[c, 1, 0] - ends[c, 0, 0], ends[c, 1, 1] - ends[c, 0, 1], ends[c, 1, 2] - ends[c, 0, 2]
    h0 = ux * ax + uy * ay + uz * az
    hd = dx * ax + dy * ay + dz * az
    reach = base + best * rate
    beyond = min(h0, h0 + hd) - half if h0 > 0.0 else -max(h0, h0 + hd) - half
    if beyond > 0.0 and beyond * beyond > reach * reach:
        return best  # the whole segment beyond one end face by more than the reach
    w0 = (ux - h0 * ax, uy - h0 * ay, uz - h0 * az)
    wd = (dx - hd * ax, dy - hd * ay, dz - hd * az)
    v_lo, g_lo = _cylinder_terms(h0, hd, w0, wd, half, radius, 0.0)
    if g_lo >= 0.0 or v_lo <= base * base:
        return _steps_of(v_lo, base, rate, best)
    v_hi, g_hi = _cylinder_terms(h0, hd, w0, wd, half, radius, 1.0)
    if g_hi <= 0.0 or v_hi <= base * base:
        return _steps_of(v_hi, base, rate, best)
    least = min(v_lo, v_hi)
    steps = _steps_of(least, base, rate, best)
    lo, hi = 0.0, 1.0
    for _ in range(60):
        cross = (v_hi - v_lo + 2.0 * (g_lo * lo - g_hi * hi)) / (2.0 * (g_lo - g_hi))
        bound = v_lo + 2.0 * g_lo * (cross - lo)
        edge = base + steps * rate
        if bound > edge * edge:
            return steps  # the minimum is above the edge of the steps the least value allows: they stand
        mid = 0.5 * (lo + hi)
        value, slope = _cylinder_terms(h0, hd, w0, wd, half, radius, mid)
        if value < least:
            least = value
            if least <= base * base:
                return -1
            steps = _steps_of(least, base, rate, best)
        if slope > 0.0:
            hi, v_hi, g_hi = mid, value, slope
        elif slope < 0.0:
            lo, v_lo, g_lo = mid, value, slope
        else:
            return steps
    return steps


@njit(cache=True)
def pair_floor(first, second, round_shape, joint, lower, upper, samples, work, scene) -> float:
    """A lower bound [m] on the distance over ``joint``'s whole range [``lower``, ``upper``] [rad] (the other joints
    at 0) of the capsule segments ``first`` and ``second`` (a self pair), or with ``round_shape`` of the round shape
    ``first`` and the capsule segment ``second`` (radii not taken off): the least of ``samples`` evenly spaced states
    (at least 2). The caller takes off what the pair can close in between two samples (for a pair that only
    ``joint`` moves apart or together, the distance depends on it alone)."""
    rotations, translations, ends = work
    cylinders = scene[7]
    q = np.zeros((1, lower.shape[0]))
    least = math.inf
    c, d = first, second
    for i in range(samples):
        q[0, joint] = lower[joint] + (upper[joint] - lower[joint]) * i / (samples - 1)
        capsule_segments(q, 0, scene[0], scene[1], scene[2], scene[3], scene[4], rotations, translations, ends)
        if round_shape:
            sq = round_sq(ends, d, cylinders, c, -1.0)
        else:
            sq = segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1],
                                    ends[c, 1, 2], ends[d, 0, 0], ends[d, 0, 1], ends[d, 0, 2], ends[d, 1, 0],
                                    ends[d, 1, 1], ends[d, 1, 2])
        least = min(least, math.sqrt(sq))
    return least
