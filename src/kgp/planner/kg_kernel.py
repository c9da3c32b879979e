"""kg-b's query loop compiled (numba): :func:`kgp.planner.kg.bidirectional`, its repair and its shortening
in kernel calls, on the fast backend's packed scene (:meth:`kgp.collision.CollisionChecker.kernel_scene`).

One planning step here is one step of the Python loop, in the same order: both frontiers' predictions in one
forward pass (:func:`kgp.model.inference._forward`, the network's arrays and the workspace's plan passed in),
each checked as :func:`kgp.planner.kg._feasible` checks it (the state inside the limits and free, then the
motion from the frontier, or to it on the backward branch), the infeasible rows repaired as
:func:`kgp.planner.repair.repair` repairs them (the fractions of the step, each candidate clamped and moved
down the penalty's gradient by :func:`kgp.planner.repair._penalty_kernel` as ``Projector.project`` moves it),
then the straight motion between the frontiers. States are checked by the kernels rrtconnect-fast uses
(:func:`kgp.planner.rrtconnect_kernel.free`, motions by :func:`~kgp.planner.rrtconnect_kernel.check_motion`:
the checker's answers, with stretches proved free), so each test answers as the checker would.

numba has no clock: :func:`search` returns after about ``budget`` units of work (a checked state is one, a
forward pass or a gradient call :data:`COSTLY`) and the caller looks at the time between calls; its state
lives in the caller's arrays, so the next call goes on where the last stopped.

A fresh search first asks what :func:`kgp.contract.query.plan_query` and
:meth:`kgp.planner.kg.NeuralPlanner._solve` ask: both ends valid (else :data:`REFUSED`; the caller asks
:func:`kgp.contract.result.query_problem` why), then the straight motion (:data:`STRAIGHT` when it is valid).

``state`` (8,) int64, zeros for a fresh search: [0] :data:`RUNNING`, :data:`CONNECTED`, :data:`INFEASIBLE` (an
infeasible prediction with ``strict``), :data:`STALLED` (both branches), :data:`SPENT` (the step budget),
:data:`REFUSED` or :data:`STRAIGHT`; [1] / [2] the forward / backward branch's rows; [3] network calls; [4]
repaired steps; [5] / [6] each branch's streak of steps that needed repair; [7] 1 once the ends are checked. ``ints``: :data:`MAX_STEPS`, :data:`FRONTIER`, :data:`STRICT`, :data:`BUDGET`,
:data:`RETARGET`, :data:`REPAIR_STEPS`, :data:`GAUSS_NEWTON` (see :class:`kgp.planner.kg.KGOptions`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from kgp.geometry.borrowed import borrowed, borrowed_scene
from kgp.model.inference import _forward
from kgp.planner.repair import _penalty_kernel
from kgp.planner.rrtconnect_kernel import check_motion, free, scratch
from kgp.planner.rrtconnect_shorten import _contract, _shortcut

RUNNING, CONNECTED, INFEASIBLE, STALLED, SPENT, REFUSED, STRAIGHT = 0, 1, 2, 3, 4, 5, 6
MAX_STEPS, FRONTIER, STRICT, BUDGET, RETARGET, REPAIR_STEPS, GAUSS_NEWTON = range(7)
#: What a forward pass or a gradient call counts against a call's budget, in checked states (each costs
#: about as much as 10-20 state checks).
COSTLY = 16


@njit(cache=True)
def _valid(p, geometry, checks, scene, counted) -> bool:
    """:meth:`~kgp.collision.CollisionChecker.is_valid` of ``p`` (dof,): inside the limits (NaN fails) and free."""
    lower, upper = geometry[0], geometry[1]
    q, work = checks[0], checks[1]
    for j in range(p.shape[0]):
        if not lower[j] <= p[j] <= upper[j]:
            return False
        q[0, j] = p[j]
    counted[0] += 1
    return free(q, work, scene)


@njit(cache=True)
def _motion(a, b, geometry, checks, scene, counted) -> bool:
    """:meth:`~kgp.collision.CollisionChecker.is_motion_valid` of ``a -> b`` (both valid)."""
    q, work, fifo, grown, spread = checks
    found = check_motion(a, b, geometry[2], q, work, fifo, scene, geometry[3], grown, geometry[4], spread)
    counted[0] += abs(found)
    return found > 0


@njit(cache=True)
def _feasible(current, proposal, backward, geometry, checks, scene, counted) -> bool:
    """:func:`kgp.planner.kg._feasible`: the state, then the motion in the direction the path runs."""
    if not _valid(proposal, geometry, checks, scene, counted):
        return False
    if backward:
        return _motion(proposal, current, geometry, checks, scene, counted)
    return _motion(current, proposal, geometry, checks, scene, counted)


@njit(cache=True)
def _project(row, geometry, steps, step_rad, gauss_newton, penalty, counted) -> None:
    """``Projector.project`` of one configuration ``row`` (1, dof), in place: clamped to the limits, then at most
    ``steps`` steps down the penalty's gradient (the largest joint by ``step_rad``, or the shorter Gauss-Newton
    step), each clamped; in the numpy version's arithmetic."""
    lower, upper = geometry[0], geometry[1]
    dof = row.shape[1]
    for j in range(dof):
        row[0, j] = min(max(row[0, j], lower[j]), upper[j])
    for _ in range(steps):
        value, grad = _penalty_kernel(row, *penalty)
        counted[1] += 1
        if not value[0] > 0:
            break
        largest, norm = 1e-300, 0.0
        for j in range(dof):
            largest = max(largest, abs(grad[0, j]))
            norm += grad[0, j] * grad[0, j]
        scale = 2.2 * value[0] / max(norm, 1e-300)
        newton = False
        if gauss_newton:
            biggest = 0.0
            for j in range(dof):
                biggest = max(biggest, abs(scale * grad[0, j]))
            newton = biggest < step_rad
        for j in range(dof):
            move = scale * grad[0, j] if newton else step_rad * grad[0, j] / largest
            row[0, j] = min(max(row[0, j] - move, lower[j]), upper[j])


@njit(cache=True)
def _repair(frontiers, proposals, ok, fractions, options, geometry, checks, scene, penalty, counted) -> None:
    """:func:`kgp.planner.repair.repair` of the rows of ``proposals`` (2, dof) that are not ``ok`` (2,), in place;
    row 1 is the backward branch. ``options``: (steps, step_rad, gauss_newton) of the projection."""
    dof = proposals.shape[1]
    original = proposals.copy()
    candidate = np.empty((1, dof))
    before = np.empty(dof)
    for fraction in fractions:
        if ok[0] and ok[1]:
            break
        for r in range(2):
            if ok[r]:
                continue
            for j in range(dof):
                candidate[0, j] = frontiers[r, j] + fraction * (original[r, j] - frontiers[r, j])
                before[j] = candidate[0, j]
            _project(candidate, geometry, options[0], options[1], options[2], penalty, counted)
            if fraction == 1.0 and np.all(before == candidate[0]):
                continue  # the checker has already refused this very state or motion
            moved = candidate[0]
            if not _valid(moved, geometry, checks, scene, counted):
                continue
            if _motion(moved, frontiers[r], geometry, checks, scene, counted) if r == 1 else \
                    _motion(frontiers[r], moved, geometry, checks, scene, counted):
                proposals[r] = moved
                ok[r] = True


@njit(cache=True)
def _aims(forward, backward, state, start, goal, ints):
    """The frontiers (2, dof) and what each branch aims at (2, dof), as :func:`kgp.planner.kg.bidirectional`."""
    dof = start.shape[0]
    frontiers, aims = np.empty((2, dof)), np.empty((2, dof))
    frontiers[0], frontiers[1] = forward[state[1] - 1], backward[state[2] - 1]
    if ints[FRONTIER]:
        aims[0], aims[1] = frontiers[1], frontiers[0]
    else:
        aims[0], aims[1] = goal, start
    if ints[RETARGET]:  # a branch repaired again and again aims at the other branch's frontier
        for r in range(2):
            if state[5 + r] >= ints[RETARGET]:
                aims[r] = frontiers[1 - r]
    return frontiers, aims


@njit(cache=True)
def _step(forward, backward, state, start, goal, ints, fractions, projection, geometry, checks, scene, network,
          penalty, counted) -> None:
    """One planning step of :func:`kgp.planner.kg.bidirectional` (the module docstring); updates ``state``."""
    q, work, fifo, grown, spread = checks
    checks = (borrowed(q), (borrowed(work[0]), borrowed(work[1]), borrowed(work[2])),
              (borrowed(fifo[0]), borrowed(fifo[1]), borrowed(fifo[2])), borrowed(grown), borrowed(spread))
    frontiers, aims = _aims(forward, backward, state, start, goal, ints)
    predicted = _forward(frontiers.astype(np.float32), aims.astype(np.float32),
                         np.zeros((frontiers.shape[0], 12, 0), dtype=np.float32), *network)
    proposal = predicted.astype(np.float64)
    state[3] += 1
    counted[1] += 1
    can_repair = state[4] < ints[BUDGET]
    strict = ints[STRICT] != 0
    ok = np.zeros(2, dtype=np.bool_)
    ok[0] = _feasible(frontiers[0], proposal[0], False, geometry, checks, scene, counted)
    # Algorithm 1 without repair ends here when the forward branch fails: skip the backward check
    if ok[0] or not strict or can_repair:
        ok[1] = _feasible(frontiers[1], proposal[1], True, geometry, checks, scene, counted)
    plain = ok.copy()
    if not (ok[0] and ok[1]) and can_repair:
        state[4] += 1
        _repair(frontiers, proposal, ok, fractions, projection, geometry, checks, scene, penalty, counted)
    for r in range(2):
        state[5 + r] = 0 if plain[r] else state[5 + r] + 1
    if strict and not (ok[0] and ok[1]):
        state[0] = INFEASIBLE
        return
    if not (ok[0] or ok[1]):
        state[0] = STALLED
        return
    if ok[0]:
        forward[state[1]] = proposal[0]
        state[1] += 1
    if ok[1]:
        backward[state[2]] = proposal[1]
        state[2] += 1
    if _motion(forward[state[1] - 1], backward[state[2] - 1], geometry, checks, scene, counted):
        state[0] = CONNECTED


@njit(cache=True)
def _begin(start, goal, forward, backward, state, geometry, checks, scene, counted) -> None:
    """A fresh search's first questions (the module docstring) and its branches' roots."""
    state[7] = 1
    forward[0], backward[0] = start, goal
    state[1] = state[2] = 1
    if not (_valid(start, geometry, checks, scene, counted) and _valid(goal, geometry, checks, scene, counted)):
        state[0] = REFUSED
    elif _motion(start, goal, geometry, checks, scene, counted):
        state[0] = STRAIGHT


@njit(cache=True)
def search(start, goal, forward, backward, state, ints, step_rad, fractions, budget, lower, upper, resolution, levers,
           relative, near_first, rich, first, fixed, layers, mixing, offsets, head, head_offset, residual, straight, step, root,
           frames, links, local, radii, box_centre, box_rotation, box_half, box_kind, margin, pair_i, pair_j,
           self_margin, arm_a, arm_axis, arm_radii, *scene):
    """Planning steps (the module docstring) until ``state[0]`` is no longer :data:`RUNNING` or about ``budget``
    units of work were done; returns the states checked in this call.

    ``forward`` / ``backward`` (max_steps + 1, dof): the branches, row 0 the start / the goal (``state[1]``,
    ``state[2]`` rows in use). The network's arrays ``near_first`` .. ``step`` are :func:`kgp.model.inference._forward`'s
    after the configurations (the plan of a batch of 2 in one workspace); ``root`` .. ``arm_radii`` are
    :func:`kgp.planner.repair._penalty_kernel`'s; ``scene`` the checker's packed scene.
    """
    # the arguments travel as views that count no references (the caller holds them for the call; numba counts each
    # array passed to a helper with two atomic operations, and a step passes some fifty)
    v = borrowed  # a view of each argument (the kgp.geometry.borrowed docstring)
    network = (v(near_first), v(rich), v(first), v(fixed), v(layers), v(mixing), v(offsets), v(head), v(head_offset),
               v(residual), v(straight), v(step))
    penalty = (v(root), v(frames), v(links), v(local), v(radii), v(box_centre), v(box_rotation), v(box_half), v(box_kind),
               v(margin), v(pair_i), v(pair_j), v(self_margin), v(arm_a), v(arm_axis), v(arm_radii))
    geometry = (v(lower), v(upper), resolution, v(levers), v(relative))
    start, goal, forward, backward, state = v(start), v(goal), v(forward), v(backward), v(state)
    ints, fractions = v(ints), v(fractions)
    scene = borrowed_scene(scene)
    checks = scratch(lower, upper, resolution, relative, scene)
    projection = (ints[REPAIR_STEPS], step_rad, ints[GAUSS_NEWTON] != 0)
    counted = np.zeros(2, dtype=np.int64)  # states checked, forward passes and gradient calls
    if state[7] == 0:
        _begin(start, goal, forward, backward, state, geometry, checks, scene, counted)
    while state[0] == RUNNING:
        if state[3] >= ints[MAX_STEPS]:
            state[0] = SPENT
            break
        if counted[0] + COSTLY * counted[1] >= budget:
            break
        _step(forward, backward, state, start, goal, ints, fractions, projection, geometry, checks, scene, network,
              penalty, counted)
    return counted[0]


@njit(cache=True)
def shorten(path, shortcuts, seed, lower, upper, resolution, levers, relative, *scene):
    """``kg-b``'s shortening of ``path`` (N, dof), valid: contracted, then, with ``shortcuts`` > 0, that many
    seeded shortcuts and contracted again (:mod:`kgp.planner.rrtconnect_shorten`'s kernels, the rules of
    :mod:`kgp.planner.shorten`); (the path (M, dof), same ends, the states evaluated). The path is a connected
    search's (:data:`CONNECTED`): its straight motion from start to goal was found blocked by :func:`_begin` in the
    same arithmetic, so the contractions do not ask it again (the same answers, fewer states)."""
    scene = borrowed_scene(scene)
    lower, upper, levers, relative = borrowed(lower), borrowed(upper), borrowed(levers), borrowed(relative)
    work = scratch(lower, upper, resolution, relative, scene)
    buffer = np.empty((path.shape[0] + 2 * shortcuts, path.shape[1]))
    buffer[:path.shape[0]] = path
    counted = np.zeros(1, dtype=np.int64)
    count = _contract(buffer, path.shape[0], resolution, work, scene, levers, relative, counted, True)
    if shortcuts > 0:
        rng = np.empty(1, dtype=np.uint64)
        rng[0] = seed
        count = _shortcut(buffer, count, shortcuts, rng, resolution, work, scene, levers, relative, counted)
        count = _contract(buffer, count, resolution, work, scene, levers, relative, counted, True)
    return buffer[:count].copy(), counted[0]
