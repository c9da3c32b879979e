"""How fast a motion can bring each tested pair together (numba): the rates behind the proofs of
:func:`kgp.planner.rrtconnect_clearance.clear_steps`, per motion and at the state a proof starts from.

Per motion (:func:`motion_rates`), the chain's rates: a capsule's points move at most ``sum_j lever[c, j] |dq_j|``
per step index (``lever``: :func:`kgp.planner.rrtconnect_bounds.segment_levers`, the farthest a point of the
capsule's segment can lie from joint ``j``'s axis in any configuration; ``dq``: the motion's joint steps), a self
pair and a round-shape pair by their rows of ``relative``.

At a state (:func:`state_speeds`, :func:`pair_speed`), the same sums with each point's distance from each axis *at
that state*, r_j, where it is less than the chain's lever. A point turns about joint ``j``'s axis at r_j |dq_j|
per step, and r_j changes only through the joints after ``j`` on the capsule's chain (joint ``j`` keeps it, the
joints before move the axis and the point together), so by at most g_j = sum_{i after j} lever[c, i] |dq_i| per
step. Within ``k`` steps either way a point then moves at most ``A k + B k^2``, with ``A = sum_j r_j |dq_j|`` and
``B = sum_j |dq_j| g_j / 2`` (``B`` does not depend on the state: :func:`motion_rates`), which for ``k <= best`` is
at most ``(A + B best) k``: the rate a proof of at most ``best`` steps uses where it is below the chain's. The
farthest point of a segment from a line is one of its ends (the distance is convex), so r_j is the larger of the
ends'. A self pair comes together only through the joints that move one of its capsules and not the other (the
positive entries of its row of ``relative``; the capsule moved is the one with a positive lever), a round shape
through the joints of its row (the first joint left out for the base housing). Each rate bounds what it bounds
for every state within the steps, so a proof with it says free only where every state is.

Scratch: ``grown`` (C, 11 + 2 dof): columns 0-7 the capsules, 8 the state's ``A``, 9 the chain's rate, 10 ``B``,
11 + j the state's r_j, 11 + dof + j the motion's g_j; ``spread`` (4, max(P + Q, dof)): row 1 each pair's chain
rate (below 0: a pair no motion can bring into contact, :data:`kgp.planner.rrtconnect_bounds.NEVER`), row 3 the
motion's joint steps ``|dq_j|`` [rad per step index]; rows 0 and 2 unused.
"""

from __future__ import annotations

import math

from numba import njit

#: Added to every distance from an axis [m]: the rounding of the kinematics (~1e-16 m) many times over.
ROUNDING = 1e-12


@njit(cache=True)
def motion_rates(a, b, step, levers, relative, scene, grown, spread) -> None:
    """The chain's rates of the motion ``a -> b`` (dof,) of step ``step`` (1 / its step indices), each capsule's g_j and
    ``B``, into ``grown`` and ``spread`` (module docstring)."""
    joints_int = scene[0]
    dof = a.shape[0]
    for j in range(dof):
        spread[3, j] = abs(b[j] - a[j]) * step
    for c in range(levers.shape[0]):
        later, bend = 0.0, 0.0
        for k in range(joints_int.shape[0] - 1, -1, -1):  # rows run parent to child: later rows are after on the chain
            index = joints_int[k, 3]
            if index < 0:
                continue
            grown[c, 11 + dof + index] = later
            bend += spread[3, index] * later
            later += levers[c, index] * spread[3, index]
        grown[c, 9], grown[c, 10] = later, 0.5 * bend
    for p in range(relative.shape[0]):
        total = 0.0
        for j in range(dof):
            total += relative[p, j] * spread[3, j]
        spread[1, p] = total


@njit(cache=True, inline="always")
def state_speeds(rotations, translations, ends, joints_int, joints, capsule_link, levers, grown, spread) -> None:
    """r_j of every capsule at the state whose frames and segments are given (:func:`kgp.geometry.kernels.capsule_segments`)
    into ``grown[:, 11 + j]``, and ``A = sum_j r_j |dq_j|`` [m per step index] into ``grown[:, 8]`` (the steps from
    :func:`motion_rates`' ``spread[3]``). Joints outer: each axis once; inlined, as a call with a dozen arrays costs
    more than its arithmetic."""
    capsules = levers.shape[0]
    for c in range(capsules):
        grown[c, 8] = 0.0
    for k in range(joints_int.shape[0]):
        index = joints_int[k, 3]
        if index < 0:
            continue
        child = joints_int[k, 1]
        x, y, z = joints[k, 12], joints[k, 13], joints[k, 14]
        ux = rotations[child, 0, 0] * x + rotations[child, 0, 1] * y + rotations[child, 0, 2] * z
        uy = rotations[child, 1, 0] * x + rotations[child, 1, 1] * y + rotations[child, 1, 2] * z
        uz = rotations[child, 2, 0] * x + rotations[child, 2, 1] * y + rotations[child, 2, 2] * z
        scale = 1.0 / (ux * ux + uy * uy + uz * uz)
        ox, oy, oz = translations[child, 0], translations[child, 1], translations[child, 2]
        revolute = joints_int[k, 2] == 1
        step = spread[3, index]
        for c in range(capsules):
            lever = levers[c, index]
            # the own joint's lever is already the ends' distance from its axis; a prismatic chain has no proofs
            if lever > 0.0 and revolute and capsule_link[c] != child:
                vx, vy, vz = ends[c, 0, 0] - ox, ends[c, 0, 1] - oy, ends[c, 0, 2] - oz
                cx, cy, cz = vy * uz - vz * uy, vz * ux - vx * uz, vx * uy - vy * ux
                far = cx * cx + cy * cy + cz * cz
                vx, vy, vz = ends[c, 1, 0] - ox, ends[c, 1, 1] - oy, ends[c, 1, 2] - oz
                cx, cy, cz = vy * uz - vz * uy, vz * ux - vx * uz, vx * uy - vy * ux
                far = max(far, cx * cx + cy * cy + cz * cz)
                lever = min(lever, math.sqrt(far * scale) + ROUNDING)
            grown[c, 11 + index] = lever
            grown[c, 8] += lever * step


@njit(cache=True, inline="always")
def pair_speed(p, first, second, best, relative, levers, grown, spread) -> float:
    """The rate [m per step index] of pair ``p`` (a self pair of capsules ``first`` and ``second``, or a round-shape pair
    of capsule ``first``, ``second`` -1) over at most ``best`` steps from the state, after :func:`state_speeds`:
    ``A + B best`` over the joints of its row of ``relative``, with r_j and g_j of the capsule each joint moves."""
    speed, bend = 0.0, 0.0
    dof = levers.shape[1]
    for j in range(dof):
        if relative[p, j] > 0.0:
            moved = first if second < 0 or levers[first, j] > 0.0 else second
            speed += grown[moved, 11 + j] * spread[3, j]
            bend += grown[moved, 11 + dof + j] * spread[3, j]
    return speed + 0.5 * bend * best
