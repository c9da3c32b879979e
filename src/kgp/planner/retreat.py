"""Out of the pocket, second: kg-b's tool-axis retreat at each end of a query it failed (``KGOptions.retreat``).

A goal inside a shelf level, a bin, a cage or under a table is a tool pose a gripper reached along its own axis
(task regions: :mod:`kgp.sampling.task_queries`), and the way out of it is back along that axis. The network
learns it poorly: its first backward step out of such a pocket is the weakest one it makes (docs/results.md,
issue #21), while the robot's geometry knows it exactly. So where the search between a query's own ends fails
before the time limit, each end ``q`` is replaced by its *retreat* and the search runs again between them, in
the time left (and, where that fails too, between the retreats by half the distance, :data:`ATTEMPTS`): tool0's pose at ``q`` moved back along its z axis by the option's distance (where it is out of
reach, by the first of the smaller :data:`FRACTIONS` of it that is not), solved by the analytic inverse
kinematics (:func:`kgp.robot.ik.ik`, one call in most queries: ~0.7 ms), the solution nearest ``q`` taken if it
is within :data:`MOST_TURN` of it on every joint; then the first of the same fractions of the joint motion from
``q`` to it that is a valid straight motion (the whole of it: exactly the distance back along the axis; a part:
about that part of it); ``q`` itself where none is (and for a robot without an analytic IK). The path is
``q_start, retreat, ..., retreat, q_goal``, contracted (a retreat the path does not need goes). A query the
first search solves is answered as without the option. Every path is re-validated as any other
(:func:`kgp.contract.result.settle`).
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

#: Fractions of the retreat distance tried, in order: the whole distance first.
FRACTIONS = (1.0, 2.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
#: The largest joint change [rad] a retreat may ask: beyond it the IK solution is another branch of the arm.
MOST_TURN = 1.0
#: The retreat distances tried after a failed search, as shares of the option's: the whole, then half (by
#: measurement, docs/results.md: +1.3 points on the families' held-out queries, +0.6 on the 960 hard problems).
ATTEMPTS = (1.0, 0.5)


def retreat(checker: CollisionChecker, q: np.ndarray, distance: float) -> np.ndarray:
    """The configuration about ``distance`` [m] back along tool0's z axis from ``q`` (dof,) [rad], or a part of the
    way (:data:`FRACTIONS`), reached from ``q`` by a valid straight motion; ``q`` itself where none is."""
    robot = checker.robot
    if distance <= 0 or robot.dh is None:
        return q
    pose = robot.link_frames(q)[7]
    for fraction in FRACTIONS:  # the farthest pose back that the arm reaches without changing its branch
        target = pose.copy()
        target[:3, 3] -= fraction * distance * pose[:3, 2]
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


def retreated(query: Query, distance: float) -> Query:
    """``query`` between its ends' retreats (:func:`retreat`), the clock and budget unchanged."""
    start = retreat(query.checker, query.start, distance)
    goal = retreat(query.checker, query.goal, distance)
    return replace(query, start=start, goal=goal)


def spliced(query: Query, inner: Query, claim: Claim) -> Claim:
    """``claim`` of the search between ``inner``'s ends as a claim of ``query``: its path with the retreat motions
    before and after it, contracted within the query's time; any other claim unchanged."""
    if claim.status != PlanStatus.SOLVED or claim.waypoints is None:
        return claim
    path = [query.start] if not np.array_equal(query.start, inner.start) else []
    path += list(claim.waypoints)
    if not np.array_equal(query.goal, inner.goal):
        path.append(query.goal)
    t0 = time.perf_counter()
    short = contract(query.checker, np.stack(path), deadline=query.deadline)
    return replace(claim, waypoints=short, simplification_time_s=claim.simplification_time_s + time.perf_counter() - t0)


def second_attempt(query: Query, claim: Claim, distance: float, search: Callable[[Query], Claim]) -> Claim:
    """``claim``, the search between ``query``'s own ends, where it solved the query, ran out of time or
    ``distance`` is 0; else the searches between the ends' retreats at each of :data:`ATTEMPTS` of ``distance``
    in turn (:func:`_from_retreats`) until one solves it or the time is out, with every search's counts."""
    for share in ATTEMPTS:
        if claim.status != PlanStatus.FAILED or distance <= 0 or query.elapsed() >= query.time_limit:
            return claim
        claim = _from_retreats(query, claim, share * distance, search)
    return claim


def _from_retreats(query: Query, claim: Claim, distance: float, search: Callable[[Query], Claim]) -> Claim:
    """The claim of ``search`` between ``query``'s ends' retreats by ``distance`` (:func:`retreated`; the straight
    motion between them first), spliced (:func:`spliced`), its counts added to ``claim``'s (the failed search
    before it); ``claim`` itself where neither end moves."""
    inner = retreated(query, distance)
    if np.array_equal(inner.start, query.start) and np.array_equal(inner.goal, query.goal):
        return claim
    if query.checker.is_motion_valid(inner.start, inner.goal):
        again = Claim(waypoints=np.stack([inner.start, inner.goal]))
    else:
        again = search(inner)
    again = replace(again, network_calls=claim.network_calls + again.network_calls,
                    repair_rounds=claim.repair_rounds + again.repair_rounds)
    if again.status != PlanStatus.SOLVED:
        return replace(again, reason=f"{claim.reason}; from the retreats: {again.reason or again.status}")
    return spliced(query, inner, again)
