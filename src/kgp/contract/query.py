"""One query, the same steps in every planner family.

:func:`plan_query` is what a planner's ``plan`` does around its own search: the time limit is
checked (a positive, finite number of seconds: InputError otherwise), the clock and the check
count start, an end outside the limits or in collision ends the query as ``refused``
(:func:`~kgp.contract.result.query_problem`), the family's ``solve`` runs and hands back a
:class:`Claim`, a timeout reads ``timeout`` / ``time limit`` whichever family ran out, and
:func:`~kgp.contract.result.settle` re-validates and measures a claimed path. The neural
planners, OMPL's (:func:`kgp.contract.ompl.plan_ompl`) and the compiled ones go through it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kgp.contract.result import PlanResult, PlanStatus, query_problem, settle
from kgp.errors import InputError

if TYPE_CHECKING:  # the checker is only a parameter type here
    from kgp.collision import CollisionChecker

#: The reason of every ``timeout``, whichever family ran out of time.
TIME_LIMIT = "time limit"


@dataclass(frozen=True)
class Query:
    """One query as a family's solve gets it: its ends valid (or, with ``ends_checked=False``, not yet asked).

    Attributes:
        checker: the query's checker (the worker's arm in view, if any).
        start, goal: the ends (dof,) [rad], float arrays.
        time_limit: the planner's budget [s], from ``started`` on.
        seed: the query's seed (None: the planner's own choice).
        started: ``time.perf_counter()`` when the query began.
        checks_before: ``checker.checks`` when the query began.
    """

    checker: CollisionChecker
    start: np.ndarray
    goal: np.ndarray
    time_limit: float
    seed: int | None
    started: float
    checks_before: int

    @property
    def deadline(self) -> float:
        """The ``time.perf_counter()`` value at which the time limit runs out."""
        return self.started + self.time_limit

    def elapsed(self) -> float:
        """Seconds since the query began."""
        return time.perf_counter() - self.started


@dataclass(frozen=True)
class Claim:
    """What a family's solve hands back: a path it claims, or why there is none.

    Attributes:
        status: ``solved`` for a claimed path (then validated by :func:`settle`), else the outcome
            (docs/formats.md, "Planning statuses").
        waypoints: the claimed path (N, dof) [rad] or None; a non-solved claim may carry the path it
            rejected (kept as ``rejected_waypoints``).
        reason: why not solved (a ``timeout`` without one reads :data:`TIME_LIMIT`).
        simplification_time_s: the part of the planning time spent shortening [s].
        network_calls, repaired, repair_rounds: the neural planners' counts (:class:`PlanResult`).
        ompl_status: OMPL's own status string.
        planning_time_s: the family's own planning time [s] where it measures one (OMPL: the solve and the
            simplification); None: the time since the query began.
        validate: re-validate the densified path (False only for kg-hybrid's gap, validated in the whole path).
    """

    status: PlanStatus = PlanStatus.SOLVED
    waypoints: np.ndarray | None = None
    reason: str = ""
    simplification_time_s: float = 0.0
    network_calls: int = 0
    repaired: tuple[tuple[int, int], ...] = ()
    repair_rounds: int = 0
    ompl_status: str = ""
    planning_time_s: float | None = None
    validate: bool = True


def check_time_limit(time_limit: float) -> float:
    """``time_limit`` [s] as a float, or InputError unless it is a positive, finite number of seconds."""
    if not (time_limit > 0 and math.isfinite(time_limit)):
        raise InputError(f"time limit must be a positive number of seconds, got {time_limit}")
    return float(time_limit)


def plan_query(name: str, checker: CollisionChecker, start, goal, time_limit: float, solve: Callable[[Query], Claim],
               seed: int | None = None, ends_checked: bool = True) -> PlanResult:
    """Plan one query with ``solve`` (the family's search) in the steps every planner shares (the module docstring).

    Args:
        name: the planner's registry name (the result's ``planner``).
        ends_checked: ask :func:`query_problem` before ``solve``; False for a solve whose compiled search
            checks both ends itself (one kernel call instead of two from Python): it claims ``refused`` with any
            reason, and the reason and the checks are then :func:`query_problem`'s, as if it had been asked first.

    Returns:
        :func:`settle`'s result: ``refused`` without calling ``solve``, else the claim settled.
    """
    time_limit = check_time_limit(time_limit)
    started, before = time.perf_counter(), checker.checks
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if ends_checked:
        refusal = query_problem(checker, start, goal)
        if refusal:
            return _refused(name, checker, start, goal, refusal, started, before)
    claim = solve(Query(checker, start, goal, time_limit, seed, started, before))
    if claim.status == PlanStatus.REFUSED:
        checker.checks = before  # query_problem counts the ends' checks again
        return _refused(name, checker, start, goal, query_problem(checker, start, goal) or claim.reason, started, before)
    planning_time_s = time.perf_counter() - started if claim.planning_time_s is None else claim.planning_time_s
    reason = claim.reason or (TIME_LIMIT if claim.status == PlanStatus.TIMEOUT else "")
    return settle(name, checker, start, goal, claim.waypoints, status=claim.status, reason=reason,
                  planning_time_s=planning_time_s, simplification_time_s=claim.simplification_time_s,
                  collision_checks=checker.checks - before, network_calls=claim.network_calls, repaired=claim.repaired,
                  repair_rounds=claim.repair_rounds, ompl_status=claim.ompl_status, validate=claim.validate)


def _refused(name: str, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, reason: str, started: float,
             before: int) -> PlanResult:
    return settle(name, checker, start, goal, None, status=PlanStatus.REFUSED, reason=reason,
                  planning_time_s=time.perf_counter() - started, collision_checks=checker.checks - before)
