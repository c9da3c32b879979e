"""Out of the pocket, then up or in: kg-b's further searches where its first fails (``KGOptions.retreat``).

A goal inside a shelf level, a bin, a cage or under a table is a tool pose a gripper reached along its own axis
(task regions: :mod:`kgp.sampling.task_queries`), and the way out of it is back along that axis, then up, away
from the boards, the bin's walls and the table top. The network learns it poorly: its first backward step out of
such a pocket is the weakest one it makes (docs/results.md, issue #21), while the robot's geometry knows it. So
where the search between a query's own ends fails before the time limit, each end ``q`` is *moved* and the
search runs again between the two moved ends, in the time left, once for each of :data:`ATTEMPTS` until one
solves it: back along tool0's z axis by the option's distance, by half of it, by the whole of it followed by a
lift of :data:`LIFT_M` along the base frame's z axis, and by the whole of it followed by a tuck of
:data:`TUCK_M` (level, toward the base's axis: the arm drawn in).

A move of tool0 by an offset (:func:`move`): the pose at ``q`` translated by the offset (where it is out of reach,
by the first of the smaller :data:`FRACTIONS` of it that is not), solved by the analytic inverse kinematics
(:func:`kgp.robot.ik.ik`, one call in most queries: ~0.7 ms), the solution nearest ``q`` taken if it is within
:data:`MOST_TURN` of it on every joint; then the first of the same fractions of the joint motion from ``q`` to it
that is a valid straight motion (the whole of it: exactly the offset; a part: about that part of it); ``q``
itself where none is (and for a robot without an analytic IK). The path is ``q_start, its moves, ..., the goal's
moves backwards, q_goal``, contracted (a move the path does not need goes). A query the first search solves is
answered as without the option. Every path is re-validated as any other (:func:`kgp.contract.result.settle`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.query import Claim, Query
from kgp.contract.result import PlanStatus
from kgp.planner.shorten import contract
from kgp.robot.ik import ik

#: Fractions of a move tried, in order: the whole move first.
FRACTIONS = (1.0, 2.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
#: The largest joint change [rad] a move may ask: beyond it the IK solution is another branch of the arm.
MOST_TURN = 1.0
#: The lift [m] along the base frame's z axis after a retreat, in the third search.
LIFT_M = 0.4
#: The tuck [m] after a retreat, in the fourth: tool0 moved level toward the base's z axis (the arm drawn in).
TUCK_M = 0.3
#: The searches after a failed one, in turn, each a list of legs: ``("back", share)``: back along tool0's z axis by
#: that share of the retreat distance; ``("up", m)``: a lift; ``("in", m)``: a tuck. By measurement
#: (docs/results.md, the families' 1,000 held-out queries, kg-general, kg-b-fast): one retreat 86.0%, and a half
#: one 87.3%, and the retreat with a lift 90.0% / 89.9% / 90.6% (lift 0.2 / 0.3 / 0.4 m, the same minutes), and the
#: retreat with a tuck 91.6% (loaded; 0.45 m: 91.5%).
ATTEMPTS = ((("back", 1.0),), (("back", 0.5),), (("back", 1.0), ("up", LIFT_M)), (("back", 1.0), ("in", TUCK_M)))


def move(checker: CollisionChecker, q: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The configuration that moves tool0 by about ``offset`` (3,) [m, base frame] from ``q`` (dof,) [rad], or a
    part of the way (:data:`FRACTIONS`), reached from ``q`` by a valid straight motion; ``q`` itself where none is."""
    robot = checker.robot
    if robot.dh is None or not np.any(offset):
        return q
    pose = robot.link_frames(q)[7]
    for fraction in FRACTIONS:  # the farthest pose that the arm reaches without changing its branch
        target = pose.copy()
        target[:3, 3] += fraction * offset
        solutions = ik(target, robot)
        if len(solutions):
            turn = np.abs(solutions - q).max(axis=1)
            if turn.min() <= MOST_TURN:
                away = solutions[int(np.argmin(turn))] - q
                break
    else:
        return q
    for part in FRACTIONS:  # the farthest part of the way there that is free
        candidate = q + part * away
        if checker.is_motion_valid(q, candidate):
            return candidate
    return q


def retreat(checker: CollisionChecker, q: np.ndarray, distance: float) -> np.ndarray:
    """:func:`move` by ``distance`` [m] back along tool0's z axis at ``q``."""
    if distance <= 0 or checker.robot.dh is None:
        return q
    return move(checker, q, -distance * checker.robot.link_frames(q)[7][:3, 2])


def moves(checker: CollisionChecker, q: np.ndarray, distance: float, legs,
          reached: dict | None = None) -> list[np.ndarray]:
    """The configurations ``q`` passes through [rad] along ``legs`` (:data:`ATTEMPTS`' entries; ``distance`` [m] the
    retreat's), each kept where it moved. ``reached``: where this end's earlier calls got to, by the legs so far,
    filled as it goes, so that a leg several searches begin with (the 0.3 m retreat) is solved once per query."""
    out, at = [], q
    for i, (kind, amount) in enumerate(legs):
        key = tuple(legs[: i + 1])
        nxt = reached.get(key) if reached is not None else None
        if nxt is None:
            nxt = _leg(checker, at, kind, amount, distance)
            if reached is not None:
                reached[key] = nxt
        if not np.array_equal(nxt, at):
            out.append(nxt)
            at = nxt
    return out


def _leg(checker: CollisionChecker, at: np.ndarray, kind: str, amount: float, distance: float) -> np.ndarray:
    """One leg of :func:`moves` from ``at``: ``back`` (:func:`retreat` by ``amount * distance``), ``up`` or ``in``."""
    if kind == "back":
        return retreat(checker, at, amount * distance)
    p = checker.robot.link_frames(at)[7][:3, 3]
    toward = np.array([0.0, 0.0, 1.0]) if kind == "up" else -np.array([p[0], p[1], 0.0])
    norm = float(np.linalg.norm(toward))
    if kind == "in":  # drawn in, never past the base's axis
        amount = min(amount, 0.8 * norm)
    return at if norm < 1e-6 else move(checker, at, amount * toward / norm)


def second_attempt(query: Query, claim: Claim, distance: float, search: Callable[[Query], Claim]) -> Claim:
    """``claim``, the search between ``query``'s own ends, where it solved the query, ran out of time or
    ``distance`` is 0; else the searches between the moved ends (:data:`ATTEMPTS`, :func:`_from_moved`) in turn
    until one solves it or the time is out, with every search's counts."""
    reached: tuple[dict, dict] = ({}, {})  # each end's moves so far (moves' ``reached``)
    for legs in ATTEMPTS:
        if claim.status != PlanStatus.FAILED or distance <= 0 or query.elapsed() >= query.time_limit:
            return claim
        claim = _from_moved(query, claim, distance, legs, search, reached)
    return claim


def _from_moved(query: Query, claim: Claim, distance: float, legs, search: Callable[[Query], Claim],
                reached: tuple[dict, dict]) -> Claim:
    """The claim of ``search`` between ``query``'s ends moved (:func:`moves`; the straight motion between them
    first), the moves spliced in and the path contracted within the query's time, its counts added to ``claim``'s
    (the failed search before it); ``claim`` itself where neither end moves."""
    before = moves(query.checker, query.start, distance, legs, reached[0])
    after = moves(query.checker, query.goal, distance, legs, reached[1])
    if not before and not after:
        return claim
    inner = replace(query, start=before[-1] if before else query.start, goal=after[-1] if after else query.goal)
    if query.checker.is_motion_valid(inner.start, inner.goal):
        again = Claim(waypoints=np.stack([inner.start, inner.goal]))
    else:
        again = search(inner)
    again = replace(again, network_calls=claim.network_calls + again.network_calls,
                    repair_rounds=claim.repair_rounds + again.repair_rounds)
    if again.status != PlanStatus.SOLVED or again.waypoints is None:
        return replace(again, reason=f"{claim.reason}; from the moved ends: {again.reason or again.status}")
    ahead = [query.start, *before[:-1]] if before else []  # the path's first waypoint is the last of the moves
    behind = [*after[::-1][1:], query.goal] if after else []
    path = np.stack([*ahead, *again.waypoints, *behind])
    t0 = time.perf_counter()
    short = contract(query.checker, path, deadline=query.deadline)
    return replace(again, waypoints=short, simplification_time_s=again.simplification_time_s + time.perf_counter() - t0)
