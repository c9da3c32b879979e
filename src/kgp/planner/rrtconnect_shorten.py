"""rrtconnect-fast's path shortening compiled (numba): :func:`kgp.planner.shorten.contract` and
:func:`~kgp.planner.shorten.shortcut` in one kernel call, each motion answered as
:func:`kgp.planner.rrtconnect_kernel.check_motion` answers it (the checker's answer)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kgp.geometry.borrowed import borrowed, borrowed_scene
from kgp.planner.rrtconnect_kernel import check_motion, scratch, uniform


@njit(cache=True)
def _contract(path, count, resolution, work, scene, levers, relative, counted, ends_blocked=False) -> int:
    """Lazy states contraction of ``path[:count]`` in place (from each kept waypoint to the farthest it
    reaches straight); the new count. ``ends_blocked``: the caller knows the straight motion from the first
    waypoint to the last is not valid (asked in the same arithmetic), so it is not asked again."""
    q, scratch_arrays, fifo, grown, spread = work
    kept, i, last = 1, 0, count - 1
    while i < last:
        j = last
        while j > i + 1:
            if ends_blocked and i == 0 and j == last:
                j -= 1
                continue
            checked = check_motion(path[i], path[j], resolution, q, scratch_arrays, fifo, scene, levers, grown,
                                   relative, spread)
            counted[0] += abs(checked)
            if checked > 0:
                break
            j -= 1
        path[kept] = path[j]
        kept += 1
        i = j
    return kept


@njit(cache=True)
def _point(path, i, along, lengths, s, out) -> None:
    """The point at arc length ``s`` on segment ``i`` of ``path`` into ``out`` (as shortcut computes it)."""
    t = (s - along[i]) / lengths[i]
    for j in range(path.shape[1]):
        out[j] = path[i, j] + t * (path[i + 1, j] - path[i, j])


@njit(cache=True)
def _shortcut(path, count, attempts, rng, resolution, work, scene, levers, relative, counted) -> int:
    """Seeded partial shortcuts of ``path[:count]`` in place (:func:`kgp.planner.shorten.shortcut`'s rule: two
    arc-length points on different segments joined straight when that motion and both cut pieces are valid);
    ``path`` has room for 2 more rows per attempt. The new count."""
    q, scratch_arrays, fifo, grown, spread = work
    dof = path.shape[1]
    p1, p2 = np.empty(dof), np.empty(dof)
    for _ in range(attempts):
        if count < 3:
            break
        lengths, along = np.empty(count - 1), np.zeros(count)
        for i in range(count - 1):
            total = 0.0
            for j in range(dof):
                total += (path[i + 1, j] - path[i, j]) ** 2
            lengths[i] = math.sqrt(total)
            along[i + 1] = along[i] + lengths[i]
        s1, s2 = uniform(rng) * along[-1], uniform(rng) * along[-1]
        s1, s2 = min(s1, s2), max(s1, s2)
        i1 = min(np.searchsorted(along, s1, side="right") - 1, count - 2)
        i2 = min(np.searchsorted(along, s2, side="right") - 1, count - 2)
        if i1 == i2 or lengths[i1] == 0.0 or lengths[i2] == 0.0:
            continue
        _point(path, i1, along, lengths, s1, p1)
        _point(path, i2, along, lengths, s2, p2)
        ok = True
        for a, b in ((path[i1], p1), (p1, p2), (p2, path[i2 + 1])):
            checked = check_motion(a, b, resolution, q, scratch_arrays, fifo, scene, levers, grown, relative, spread)
            counted[0] += abs(checked)
            if checked <= 0:
                ok = False
                break
        if ok:  # path[:i1 + 1], p1, p2, path[i2 + 1:]
            tail = path[i2 + 1:count].copy()
            path[i1 + 1] = p1
            path[i1 + 2] = p2
            path[i1 + 3:i1 + 3 + len(tail)] = tail
            count = i1 + 3 + len(tail)
    return count


@njit(cache=True)
def shorten(path, attempts, seed, lower, upper, resolution, levers, relative, joints_int, joints, base, capsules,
            capsule_link, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links):
    """``path`` (N, dof), valid, contracted, shortcut ``attempts`` times (seeded) and contracted again; (the
    shortened path (M, dof), same ends, never longer in joint space; the states evaluated)."""
    scene = borrowed_scene((joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs,
                            boxes, human, pad, links))
    lower, upper, levers, relative = borrowed(lower), borrowed(upper), borrowed(levers), borrowed(relative)
    work = scratch(lower, upper, resolution, relative, scene)
    rng = np.empty(1, dtype=np.uint64)
    rng[0] = seed
    buffer = np.empty((path.shape[0] + 2 * attempts, path.shape[1]))
    buffer[:path.shape[0]] = path
    counted = np.zeros(1, dtype=np.int64)
    count = _contract(buffer, path.shape[0], resolution, work, scene, levers, relative, counted)
    count = _shortcut(buffer, count, attempts, rng, resolution, work, scene, levers, relative, counted)
    count = _contract(buffer, count, resolution, work, scene, levers, relative, counted)
    return buffer[:count].copy(), counted[0]
