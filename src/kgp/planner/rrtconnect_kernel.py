"""RRTConnect (Kuffner & LaValle 2000) compiled (numba), on the packed arrays of a :class:`~kgp.geometry.scene.Scene`.

OMPL's ``RRTConnect::solve`` step for step: the trees alternate, each grows one step of at most
``range`` toward a uniform sample, the other tree then grows toward the new state until it reaches it
or is stopped; the start tree checks a motion from its node to the new state, the goal tree the new
state and then the motion from it to its node (both in the direction the path runs). States and
motions are the checker's: :func:`kgp.geometry.kernels.free_at` on each state of a motion in the
coarse-to-fine order and at the resolution of :meth:`kgp.collision.CollisionChecker.is_motion_valid`
(:func:`kgp.geometry.motions.motion_one`), so the kernel and the checker give the same answers and
counts. Nearest neighbours: brute force over the tree (joint-space Euclidean distance, as OMPL's).

The search is resumable: every array it keeps lives in the caller's ``nodes`` / ``parents`` /
``sizes`` / ``rng`` / ``state``, and one call stops after about ``budget`` checked states (the
caller looks at the clock between calls), when a tree is full (the caller grows the arrays) or after
``iterations`` samples in all.

``state`` (8,) int64, zeros for a fresh search: [0] what the last call ended with (:data:`RUNNING`,
:data:`SOLVED`, :data:`FULL`, :data:`CAPPED`, :data:`REFUSED`), [1] the tree that grows next (0 start, 1
goal), [2] / [3] the start / goal tree node of the connection (the path runs start root .. [2], then
[3] .. goal root), [4] samples drawn, [5] / [6] the trees' sizes, [7] 1 once the roots are in.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kgp.geometry.borrowed import borrowed, borrowed_scene
from kgp.geometry.kernels import capsule_segments, free_at
from kgp.geometry.motions import order_into
from kgp.planner.rrtconnect_clearance import clear_steps
from kgp.planner.rrtconnect_rates import motion_rates

RUNNING, SOLVED, FULL, CAPPED, REFUSED = 0, 1, 2, 3, 4
TRAPPED, ADVANCED, REACHED = 0, 1, 2


@njit(cache=True)
def uniform(rng) -> float:
    """A double in [0, 1) from the splitmix64 generator whose state is ``rng[0]`` (uint64)."""
    rng[0] += np.uint64(0x9E3779B97F4A7C15)
    z = rng[0]
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def free(q, work, scene) -> bool:
    """Whether the state ``q`` (1, dof) is collision-free; ``work``: (rotations, translations, ends) scratch,
    ``scene``: a Scene's packed arrays (:meth:`kgp.collision.CollisionChecker.kernel_scene`)."""
    joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, _ = (
        borrowed_scene(scene))
    q, rotations, translations, ends = borrowed(q), borrowed(work[0]), borrowed(work[1]), borrowed(work[2])
    capsule_segments(q, 0, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends)
    return free_at(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad)


@njit(cache=True)
def motion(a, b, resolution, q, work, fifo, scene) -> int:
    """The straight motion ``a -> b`` (dof,) checked as :func:`kgp.geometry.motions.motion_one` checks it (the
    ends are inside the limits here), its states written into ``q`` (1, dof); ``fifo``: (order, lows, highs)
    scratch of :func:`kgp.geometry.motions.order_into`. The states checked, negative if one collides."""
    q, work, scene = borrowed(q), (borrowed(work[0]), borrowed(work[1]), borrowed(work[2])), borrowed_scene(scene)
    dof = a.shape[0]
    largest = 0.0
    for j in range(dof):
        largest = max(largest, abs(b[j] - a[j]))
    n = max(1, math.ceil(largest / resolution - 1e-9))  # kgp.collision.motion_steps, in the same arithmetic
    step = 1.0 / n
    order = fifo[0]
    order_into(n, order, fifo[1], fifo[2])
    for position in range(n):
        index = order[position]
        if index == n:
            for j in range(dof):
                q[0, j] = b[j]
        else:
            t = index * step
            for j in range(dof):
                q[0, j] = a[j] + t * (b[j] - a[j])
        if not free(q, work, scene):
            return -(position + 1)
    return n


@njit(cache=True)
def swept(a, b, resolution, q, work, fifo, scene, levers, grown, relative, spread) -> int:
    """The answer of :func:`motion` for ``a -> b``, with fewer states evaluated. The step indices ``1..n`` are
    covered coarse to fine, one stretch ``lo..hi`` at a time: at its middle state the distances prove free every
    state within ``k`` step indices (:func:`kgp.planner.rrtconnect_clearance.clear_steps`: no pair can close its
    distance over them; ``levers`` (C, dof) [m/rad]: how far a capsule's points move per radian of each joint;
    ``relative`` (P + Q, dof): the same for a self pair, 0 for the joints that move both, then for each
    round-shape pair, 0 for a joint that turns about the shape's axis), and what is left on either side is
    covered next. Where not even the middle state is clear by the rounding slack it is checked exactly (a
    collision ends the test); a stretch of one state is checked exactly (one of two states is the middle of a
    stretch whose proof, one step wide, also covers the other). The rates are the chain's, lowered at each proof's
    state by each point's distance from each axis there (:mod:`kgp.planner.rrtconnect_rates`). Every state is thus
    checked or proved free: the answer is the checker's.
    ``grown`` (C, 11 + 2 dof) and ``spread`` (4, max(P + Q, dof)): scratch (:mod:`kgp.planner.rrtconnect_rates`). The
    states evaluated, negative if one collides.
    Its arrays go on as :func:`~kgp.geometry.borrowed.borrowed` views: the states' calls count no references."""
    q, work, scene = borrowed(q), (borrowed(work[0]), borrowed(work[1]), borrowed(work[2])), borrowed_scene(scene)
    levers, grown, relative, spread = borrowed(levers), borrowed(grown), borrowed(relative), borrowed(spread)
    lows, highs = borrowed(fifo[1]), borrowed(fifo[2])
    capsules = scene[3]
    dof = a.shape[0]
    largest = 0.0
    for j in range(dof):
        largest = max(largest, abs(b[j] - a[j]))
    n = max(1, math.ceil(largest / resolution - 1e-9))
    step = 1.0 / n
    motion_rates(a, b, step, levers, relative, scene, grown, spread)
    lows[0], highs[0] = 1, n
    head, tail, evaluated = 0, 1, 0
    while head < tail:
        lo, hi = lows[head], highs[head]
        head += 1
        mid = (lo + hi) // 2
        t = mid * step
        for j in range(dof):
            q[0, j] = b[j] if mid == n else a[j] + t * (b[j] - a[j])
        evaluated += 1
        clear = 0  # the step indices around ``mid`` proved free
        if hi - lo >= 1:  # the stretch around the middle state its distances prove free, else that state checked
            rotations, translations, ends = work
            capsule_segments(q, 0, scene[0], scene[1], scene[2], capsules, scene[4], rotations, translations, ends)
            clear = clear_steps(work, max(mid - lo, hi - mid), scene, levers, relative, grown, spread)
            if clear < 0:
                if not free_at(ends, capsules, scene[5], scene[6], scene[7], scene[8], scene[9], scene[10], scene[11]):
                    return -evaluated
                clear = 0
        elif not free(q, work, scene):
            return -evaluated
        if lo < mid - clear:
            lows[tail], highs[tail] = lo, mid - clear - 1
            tail += 1
        if mid + clear < hi:
            lows[tail], highs[tail] = mid + clear + 1, hi
            tail += 1
    return evaluated


@njit(cache=True)
def check_motion(a, b, resolution, q, work, fifo, scene, levers, grown, relative, spread) -> int:
    """:func:`swept` with ``levers`` (C, dof), :func:`motion` (the checker's order) with none (0, dof)."""
    if levers.shape[0] == 0:
        return motion(a, b, resolution, q, work, fifo, scene)
    return swept(a, b, resolution, q, work, fifo, scene, levers, grown, relative, spread)


@njit(cache=True)
def nearest(nodes, tree, size, target) -> int:
    """Index of the node of ``nodes[tree, :size]`` nearest ``target`` (dof,) (Euclidean; the first of equals)."""
    best, chosen = math.inf, 0
    for i in range(size):
        d = 0.0
        for j in range(target.shape[0]):
            e = nodes[tree, i, j] - target[j]
            d += e * e
        if d < best:
            best, chosen = d, i
    return chosen


@njit(cache=True)
def grow(nodes, parents, sizes, tree, target, reach, resolution, q, work, fifo, scene, levers, grown, relative, spread,
         counted):
    """OMPL's ``growTree``: one step of tree ``tree`` (0 start, 1 goal) from its node nearest ``target`` toward
    it, at most ``reach`` [rad] long; the new node (if the step is valid) at ``sizes[tree]`` (incremented).
    Returns :data:`TRAPPED`, :data:`ADVANCED` or :data:`REACHED`; the states checked are added to ``counted[0]``."""
    size = sizes[tree]
    near = nearest(nodes, tree, size, target)
    dof = target.shape[0]
    new = nodes[tree, size]
    d = 0.0
    for j in range(dof):
        e = target[j] - nodes[tree, near, j]
        d += e * e
    d = math.sqrt(d)
    reached = d <= reach
    if reached:
        for j in range(dof):
            new[j] = target[j]
    else:
        t = reach / d
        moved = 0.0
        for j in range(dof):
            new[j] = nodes[tree, near, j] + (target[j] - nodes[tree, near, j]) * t  # OMPL's interpolate
            moved += (new[j] - nodes[tree, near, j]) ** 2
        if math.sqrt(moved) < 2.220446049250313e-16:
            return TRAPPED
    if tree == 0:
        checked = check_motion(nodes[tree, near], new, resolution, q, work, fifo, scene, levers, grown, relative, spread)
    else:
        for j in range(dof):
            q[0, j] = new[j]
        counted[0] += 1
        if not free(q, work, scene):
            return TRAPPED
        checked = check_motion(new, nodes[tree, near], resolution, q, work, fifo, scene, levers, grown, relative, spread)
    counted[0] += abs(checked)
    if checked < 0:
        return TRAPPED
    parents[tree, size] = near
    sizes[tree] = size + 1
    return REACHED if reached else ADVANCED


@njit(cache=True)
def scratch(lower, upper, resolution, relative, scene):
    """The work arrays of :func:`check_motion`: (q (1, dof), (rotations, translations, ends), (order, lows,
    highs) long enough for any motion inside the limits, grown (C, 11 + 2 dof), spread (4, max(P + Q, dof)))."""
    dof, capsules, links = lower.shape[0], scene[3], scene[12]
    longest = 1
    for j in range(dof):  # the most steps a motion inside the limits can have
        longest = max(longest, math.ceil((upper[j] - lower[j]) / resolution) + 1)
    fifo = (np.empty(longest + 1, dtype=np.int64), np.empty(2 * longest + 3, dtype=np.int64),
            np.empty(2 * longest + 3, dtype=np.int64))
    grown = np.empty((capsules.shape[0], 11 + 2 * dof))
    grown[:, :8] = capsules
    work = (np.empty((links, 3, 3)), np.empty((links, 3)), np.empty((capsules.shape[0], 4, 3)))
    return np.empty((1, dof)), work, fifo, grown, np.empty((4, max(relative.shape[0], dof)))


@njit(cache=True)
def _begin(start, goal, nodes, parents, state, lower, upper, q, work, scene) -> int:
    """A fresh search: the roots, and whether both are inside the limits and free (else :data:`REFUSED`);
    the states checked."""
    checked = 0
    for tree, end in ((0, start), (1, goal)):
        inside = True
        for j in range(end.shape[0]):
            v = end[j]
            inside = inside and lower[j] <= v <= upper[j]  # NaN fails
            nodes[tree, 0, j] = v
            q[0, j] = v
        parents[tree, 0] = -1
        state[5 + tree] = 1
        if not inside:
            state[0] = REFUSED
            return checked
        checked += 1
        if not free(q, work, scene):
            state[0] = REFUSED
            return checked
    state[7] = 1
    return checked


@njit(cache=True)
def _path(nodes, parents, start_node, goal_node):
    """Start root .. ``start_node`` of the start tree, then ``goal_node`` .. goal root of the goal tree; (N, dof)."""
    count, node = 0, start_node
    while node >= 0:
        count, node = count + 1, parents[0, node]
    forward = count
    node = goal_node
    while node >= 0:
        count, node = count + 1, parents[1, node]
    path = np.empty((count, nodes.shape[2]))
    row, node = forward - 1, start_node
    while node >= 0:
        path[row] = nodes[0, node]
        row, node = row - 1, parents[0, node]
    row, node = forward, goal_node
    while node >= 0:
        path[row] = nodes[1, node]
        row, node = row + 1, parents[1, node]
    return path


@njit(cache=True)
def rrtconnect(start, goal, nodes, parents, rng, state, lower, upper, reach, resolution, budget, iterations, reserve,
               levers, relative, joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders,
               cylinder_pairs, boxes, human, pad, links):
    """Run the search (module docstring) until it connects the trees, about ``budget`` states were checked,
    ``iterations`` samples were drawn in all (0: no cap) or a tree has fewer than ``reserve`` free rows
    (a connection adds at most ``ceil(extent / reach)`` nodes); ``state[0]`` says which. A fresh ``state``
    (zeros) starts the trees at ``start`` and ``goal`` (:data:`REFUSED` if either is outside the limits or in
    collision). Returns (the states checked in this call, the path (N, dof) once solved, else (0, dof))."""
    # the scene's arrays come one by one (numba types a tuple argument in Python at every call: ~100 us) and
    # travel as one tuple from here on; the arguments as views that count no references (the caller holds them)
    scene = borrowed_scene((joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs,
                            boxes, human, pad, links))
    nodes, parents, rng, state = borrowed(nodes), borrowed(parents), borrowed(rng), borrowed(state)
    lower, upper, levers, relative = borrowed(lower), borrowed(upper), borrowed(levers), borrowed(relative)
    dof = lower.shape[0]
    capacity = nodes.shape[1]
    q, work, fifo, grown, spread = scratch(lower, upper, resolution, relative, scene)
    counted = np.zeros(1, dtype=np.int64)
    if state[7] == 0:
        counted[0] = _begin(start, goal, nodes, parents, state, lower, upper, q, work, scene)
        if state[0] == REFUSED:
            return counted[0], np.empty((0, dof))
    sample = np.empty(dof)
    sizes = state[5:7]
    state[0] = RUNNING
    while counted[0] < budget:
        if iterations > 0 and state[4] >= iterations:
            state[0] = CAPPED
            break
        if sizes[0] + reserve > capacity or sizes[1] + reserve > capacity:
            state[0] = FULL
            break
        tree = state[1]
        state[1] = 1 - tree
        state[4] += 1
        for j in range(dof):
            sample[j] = lower[j] + (upper[j] - lower[j]) * uniform(rng)
        if grow(nodes, parents, sizes, tree, sample, reach, resolution, q, work, fifo, scene, levers, grown, relative, spread,
                counted) == TRAPPED:
            continue
        added = sizes[tree] - 1
        target = nodes[tree, added]
        other = 1 - tree
        code = ADVANCED
        while code == ADVANCED:
            code = grow(nodes, parents, sizes, other, target, reach, resolution, q, work, fifo, scene, levers, grown,
                        relative, spread, counted)
        if code == REACHED:
            joined = sizes[other] - 1  # the same state as ``added``: the path keeps one of the two
            start_node, goal_node = (added, joined) if tree == 0 else (joined, added)
            if parents[0, start_node] >= 0:
                start_node = parents[0, start_node]
            else:
                goal_node = parents[1, goal_node]
            state[0], state[2], state[3] = SOLVED, start_node, goal_node
            return counted[0], _path(nodes, parents, start_node, goal_node)
    return counted[0], np.empty((0, dof))
