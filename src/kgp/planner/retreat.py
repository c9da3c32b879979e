"""Out of the pocket, then up or in: kg-b's further searches where its first fails (``KGOptions.retreat``).

A goal inside a shelf level, a bin, a cage or under a table is a tool pose a gripper reached along its own axis
(task regions: :mod:`kgp.sampling.task_queries`), and the way out of it is back along that axis, then up, away
from the boards, the bin's walls and the table top. The network learns it poorly: its first backward step out of
such a pocket is the weakest one it makes (docs/results.md, issue #21), while the robot's geometry knows it. So
where the search between a query's own ends fails before the time limit, each end ``q`` is *moved* and the
search runs again between the two moved ends, in the time left, once for each of :data:`ATTEMPTS` until one
solves it: back along tool0's z axis by the option's distance, then a lift of :data:`HOP_M` along the base frame's
z axis and a tuck of :data:`TUCK_M` (level, toward the base's axis: the arm drawn in); the retreat alone; with a lift
of :data:`LIFT_M`; with the tuck; half the retreat; the retreat, a drop and the tuck.

A move of tool0 by an offset (:func:`move`) follows the straight line of tool0's positions, its orientation kept,
in steps of at most :data:`STEP_M`: each step the analytic inverse kinematics solution (:func:`kgp.robot.ik.ik`,
~0.5 ms) nearest the step before, taken if it is within :data:`STEP_TURN` on every joint and the straight joint
motion to it is valid, up to the first step that is not (the end moves part of the way, or not at all; a robot
without an analytic IK does not move). The steps keep tool0 on the line through a cage's window or out from
under a board, where one joint motion to the line's end (the first version) cut the corner into it. A retreat
(:func:`back`) whose line is blocked before its end takes the farthest of the lines of a cone about tool0's axis
(:data:`CONE_DEG`): a task goal's tool is tilted up to 30 deg from its pocket's own axis, and straight back along
it the wrist meets the window's edge. The path is ``q_start, its moves, ..., the goal's moves backwards, q_goal``,
contracted (a move the path does not need goes). A query the first search solves is
answered as without the option. Every path is re-validated as any other (:func:`kgp.contract.result.settle`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.query import Claim, Query
from kgp.contract.result import PlanStatus
from kgp.planner.shorten import contract
from kgp.robot.ik import ik

#: The longest step [m] of tool0 along a move's line: each step one IK solution and one checked straight motion.
STEP_M = 0.05
#: The largest joint change [rad] of one step: beyond it the nearest IK solution is another branch of the arm.
STEP_TURN = 0.5
#: Where the line back along tool0's z axis is blocked before its end, the lines tilted from it by these angles
#: [deg], at :data:`CONE_AZIMUTHS` evenly spaced turns about it, are tried, and the one that gets farthest back is
#: taken: a pocket's own axis (a cage's window, a shelf level) is up to 30 deg off a tilted tool's.
CONE_DEG = (20.0, 35.0)
CONE_AZIMUTHS = 8
#: The lift [m] along the base frame's z axis after a retreat, in the third search.
LIFT_M = 0.4
#: The tuck [m] after a retreat, in the fourth: tool0 moved level toward the base's z axis (the arm drawn in).
TUCK_M = 0.3
#: The lift [m] of the first further search, between its retreat and its tuck.
HOP_M = 0.2
#: The drop [m] of the last, between its retreat and its tuck (under a board that overhangs the retreat's end).
DROP_M = 0.2
#: The searches after a failed one, in turn, each a list of legs: ``("back", share)``: back along tool0's z axis by
#: that share of the retreat distance; ``("up", m)``: a lift (a drop where negative); ``("in", m)``: a tuck. By
#: measurement (docs/results.md, issue #21, kg-general, kg-b-fast, the families' held-out task queries and two
#: validation draws): the retreat, a lift of :data:`HOP_M` and a tuck solve the most failures alone, so they run
#: first; then the retreat alone, with a lift of :data:`LIFT_M`, with a tuck, half of it, and the retreat, a drop
#: of :data:`DROP_M` and a tuck.
ATTEMPTS = ((("back", 1.0), ("up", HOP_M), ("in", TUCK_M)), (("back", 1.0),), (("back", 1.0), ("up", LIFT_M)),
            (("back", 1.0), ("in", TUCK_M)), (("back", 0.5),), (("back", 1.0), ("up", -DROP_M), ("in", TUCK_M)))


def move(checker: CollisionChecker, q: np.ndarray, offset: np.ndarray, deadline: float = math.inf) -> list[np.ndarray]:
    """The configurations [rad] that carry tool0 from its pose at ``q`` (dof,) along the straight line by ``offset``
    (3,) [m, base frame], in steps of at most :data:`STEP_M`, each the inverse kinematics solution nearest the one
    before (at most :data:`STEP_TURN` away on every joint) and reached from it by a valid straight motion, up to the
    first step that is not: empty where none is (and for a robot without an analytic IK). No step begins after
    ``deadline`` (a ``time.perf_counter()`` value: the query's)."""
    robot = checker.robot
    if robot.dh is None or not np.any(offset):
        return []
    pose = robot.link_frames(q)[7]
    steps = max(1, math.ceil(float(np.linalg.norm(offset)) / STEP_M - 1e-9))
    chain: list[np.ndarray] = []
    at = q
    for k in range(1, steps + 1):
        if time.perf_counter() > deadline:  # the query's time is out: as far as it got
            break
        target = pose.copy()
        target[:3, 3] += offset * (k / steps)
        solutions = ik(target, robot)
        if not len(solutions):
            break
        turn = np.abs(solutions - at).max(axis=1)
        if turn.min() > STEP_TURN:  # beyond it the nearest solution is another branch of the arm
            break
        nxt = solutions[int(np.argmin(turn))]
        if not checker.is_motion_valid(at, nxt):
            break
        chain.append(nxt)
        at = nxt
    return chain


def back(checker: CollisionChecker, q: np.ndarray, distance: float, deadline: float = math.inf) -> list[np.ndarray]:
    """:func:`move` by ``distance`` [m] back along tool0's z axis at ``q``; where that line is blocked before its end,
    the longest of the moves back along the lines of the cone about it (:data:`CONE_DEG`, :data:`CONE_AZIMUTHS`),
    the first found where several go the whole way; empty for a robot without an analytic IK or no distance."""
    if checker.robot.dh is None or distance <= 0:
        return []
    z = checker.robot.link_frames(q)[7][:3, 2]
    best = move(checker, q, -distance * z, deadline)
    whole = max(1, math.ceil(distance / STEP_M - 1e-9))
    if len(best) >= whole:
        return best
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(z, helper)
    u /= np.linalg.norm(u)
    v = np.cross(z, u)
    for tilt in np.radians(CONE_DEG):
        for phi in np.linspace(0.0, 2.0 * math.pi, CONE_AZIMUTHS, endpoint=False):
            line = math.cos(tilt) * z + math.sin(tilt) * (math.cos(phi) * u + math.sin(phi) * v)
            chain = move(checker, q, -distance * line, deadline)
            if len(chain) > len(best):
                best = chain
                if len(best) >= whole:
                    return best
    return best


def moves(checker: CollisionChecker, q: np.ndarray, distance: float, legs,
          reached: dict | None = None, deadline: float = math.inf) -> list[np.ndarray]:
    """The configurations ``q`` passes through [rad] along ``legs`` (:data:`ATTEMPTS`' entries; ``distance`` [m] the
    retreat's), every step of every leg that moved. ``reached``: the steps this end's earlier calls took, by the legs
    so far, filled as it goes, so that a leg several searches begin with (the 0.3 m retreat) is solved once per
    query. ``deadline``: :func:`move`'s."""
    out: list[np.ndarray] = []
    at = q
    for i, (kind, amount) in enumerate(legs):
        key = tuple(legs[: i + 1])
        chain = reached.get(key) if reached is not None else None
        if chain is None:
            chain = _leg(checker, at, kind, amount, distance, deadline)
            if reached is not None:
                reached[key] = chain
        if chain:
            out.extend(chain)
            at = chain[-1]
    return out


def _leg(checker: CollisionChecker, at: np.ndarray, kind: str, amount: float, distance: float,
         deadline: float = math.inf) -> list[np.ndarray]:
    """One leg of :func:`moves` from ``at``: ``back`` (by ``amount * distance`` along tool0's z axis), ``up`` or ``in``."""
    if kind == "back":
        return back(checker, at, amount * distance, deadline)
    p = checker.robot.link_frames(at)[7][:3, 3]
    toward = np.array([0.0, 0.0, 1.0]) if kind == "up" else -np.array([p[0], p[1], 0.0])
    norm = float(np.linalg.norm(toward))
    if kind == "in":  # drawn in, never past the base's axis
        amount = min(amount, 0.8 * norm)
    return [] if norm < 1e-6 else move(checker, at, amount * toward / norm, deadline)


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
    before = moves(query.checker, query.start, distance, legs, reached[0], query.deadline)
    after = moves(query.checker, query.goal, distance, legs, reached[1], query.deadline)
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
