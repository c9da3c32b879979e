"""One status, one result, one way a path is accepted.

Every planner (the neural ones, OMPL's, the oracle's RRT*) hands its claim to
:func:`settle`, which re-validates a claimed path end to end with the query's
checker and measures it, so a result reads the same whichever planner made it.

Counts and times (one convention for every planner):

- ``collision_checks``: configurations the *planner* checked (planning and
  simplification); ``validation_checks``: those :func:`settle` checked to accept
  the path. The same path costs the same ``validation_checks`` whichever planner
  returned it.
- ``planning_time_s``: the planner's wall time [s], simplification included,
  validation excluded; ``simplification_time_s`` is the simplification's share of
  it; ``validation_time_s`` is spent after it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Protocol

import numpy as np

from kgp.robot.metrics import ee_path_length, joint_path_length

if TYPE_CHECKING:  # the checker is only a parameter type here
    from kgp.collision import CollisionChecker


class PlanStatus(str, Enum):
    """How a query ended. Only :attr:`SOLVED` is a success; the values are what files store.

    Each means the same in every planner family (docs/formats.md, "Planning statuses").
    """

    #: An exact path from start to goal that the checker re-validated end to end.
    SOLVED = "solved"
    #: No path, and the planner gave up before its time limit (step budget or sample cap spent,
    #: an infeasible prediction, a failed repair, BFMT*'s sample batch spent, a caller's stop).
    FAILED = "failed"
    #: No path when the time limit ran out (every family: OMPL's, the neural planners', rrtconnect-fast).
    TIMEOUT = "timeout"
    #: A path was returned but it misses the start or goal exactly, or collides.
    INVALID = "invalid"
    #: OMPL returned a path that stops short of the goal.
    APPROXIMATE = "approximate"
    #: The query has no answer as asked: its start or goal is outside the joint limits or in
    #: collision (:func:`query_problem`, checked before planning). No planner is at fault:
    #: benchmarks count such problems apart instead of as a planner's failure.
    REFUSED = "refused"

    def __str__(self) -> str:  # "solved", not "PlanStatus.SOLVED", in messages and f-strings
        return self.value

    __format__ = str.__format__


def _no_path(dof: int = 6) -> np.ndarray:
    """An empty path, (0, dof); a result made without a checker (a field's default) is a 6-axis arm's."""
    return np.zeros((0, dof))


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What any planner returns for one start/goal query.

    Attributes:
        planner: registry name of the planner that produced it (``kg-b``, ``rrtstar`` ...).
        status: a :class:`PlanStatus` (a ``str``: compares equal to ``"solved"`` ...).
        waypoints: the accepted path [rad], (N, 6), straight joint-space segments between
            waypoints; (0, 6) unless solved.
        planning_time_s: the planner's wall time [s], simplification included, validation excluded.
        simplification_time_s: the part of ``planning_time_s`` spent shortening the path [s].
        validation_time_s: wall time of the re-validation by :func:`settle` [s].
        ee_path_length_m: flange path length of the densified path [m] (NaN unless solved).
        joint_path_length_rad: joint-space length [rad] (NaN unless solved).
        collision_checks: configurations the planner checked (planning and simplification).
        validation_checks: configurations checked to accept the path (0 when none was claimed).
        network_calls: batched forward passes of the motion generator (neural planners).
        repaired: waypoint index ranges ``(i, j)`` of stretches that came from repair.
        repair_rounds: planning steps of a neural planner whose infeasible prediction went
            through :func:`kgp.planner.repair.repair`.
        reason: why it failed (empty when solved).
        ompl_status: OMPL's own status string (``Exact solution`` ...; empty for other planners).
        rejected_waypoints: the path a planner returned that was not accepted (approximate or
            invalid) [rad], (M, 6), kept for diagnosis; (0, 6) otherwise.
    """

    planner: str
    status: PlanStatus
    waypoints: np.ndarray
    planning_time_s: float
    _: dataclasses.KW_ONLY
    simplification_time_s: float = 0.0
    validation_time_s: float = 0.0
    ee_path_length_m: float = math.nan
    joint_path_length_rad: float = math.nan
    collision_checks: int = 0
    validation_checks: int = 0
    network_calls: int = 0
    repaired: tuple[tuple[int, int], ...] = ()
    repair_rounds: int = 0
    reason: str = ""
    ompl_status: str = ""
    rejected_waypoints: np.ndarray = field(default_factory=_no_path)

    def __post_init__(self) -> None:
        # a plain string status ("solved") is accepted and stored as the enum; an unknown one is a bug
        object.__setattr__(self, "status", PlanStatus(self.status))

    @property
    def success(self) -> bool:
        return self.status == PlanStatus.SOLVED

    @property
    def total_time_s(self) -> float:
        """Planning plus validation [s]."""
        return self.planning_time_s + self.validation_time_s


class Planner(Protocol):
    """Anything that plans a query in a checker's workspace."""

    name: str

    def plan(self, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, time_limit: float = 1.0,
             seed: int | None = None) -> PlanResult:
        """Plan from ``start`` to ``goal`` ((6,) [rad]) within ``time_limit`` [s]."""
        ...


def endpoint_problem(waypoints: np.ndarray, start: np.ndarray, goal: np.ndarray) -> str:
    """Why ``waypoints`` does not run exactly from ``start`` to ``goal`` (bit for bit); ``""`` if it does."""
    if waypoints.ndim != 2 or waypoints.shape[1] != len(start) or len(waypoints) < 2:
        return f"a path needs at least 2 waypoints of {len(start)} joints, got shape {waypoints.shape}"
    if not np.array_equal(waypoints[0], start):
        return "the path does not start exactly at the start"
    if not np.array_equal(waypoints[-1], goal):
        return "the path does not end exactly at the goal"
    return ""


def query_problem(checker: CollisionChecker, start: np.ndarray, goal: np.ndarray) -> str:
    """Why no path can join ``start`` and ``goal`` ((6,) each [rad]); ``""`` if both are valid.

    An endpoint outside the joint limits (or not finite) or in collision by ``checker``
    makes the query unanswerable: every planner returns :attr:`PlanStatus.REFUSED` with
    this line instead of spending its time limit on it. Costs at most two state checks.
    """
    for what, q in (("start", start), ("goal", goal)):
        q = np.asarray(q, dtype=float)
        if q.shape == (checker.robot.dof,) and checker.is_valid(q):  # the common case first: one kernel call
            continue
        if q.shape != (checker.robot.dof,) or not np.all(np.isfinite(q)) or not checker.robot.within_limits(q[None])[0]:
            return f"the {what} is outside the joint limits"
        return f"the {what} is in collision"
    return ""


def validate_path(checker: CollisionChecker, waypoints: np.ndarray, start: np.ndarray, goal: np.ndarray) -> str:
    """Why ``waypoints`` (N, 6) is not a valid path from ``start`` to ``goal``; ``""`` if it is.

    The endpoints must match exactly (bit for bit), and every segment, densified
    at the checker's resolution, must be collision-free.
    """
    waypoints = np.asarray(waypoints, dtype=float)
    problem = endpoint_problem(waypoints, np.asarray(start, dtype=float), np.asarray(goal, dtype=float))
    if problem:
        return problem
    bad = checker.first_invalid_segment(waypoints)
    if bad is not None:
        return "the start state is invalid" if bad == -1 else f"segment {bad} -> {bad + 1} collides"
    return ""


def settle(
    planner: str,
    checker: CollisionChecker,
    start: np.ndarray,
    goal: np.ndarray,
    waypoints: np.ndarray | None,
    *,
    planning_time_s: float,
    collision_checks: int,
    status: str = PlanStatus.SOLVED,
    reason: str = "",
    simplification_time_s: float = 0.0,
    network_calls: int = 0,
    repaired: Iterable[tuple[int, int]] = (),
    repair_rounds: int = 0,
    ompl_status: str = "",
    validate: bool = True,
) -> PlanResult:
    """The result of a planner's claim: a claimed path is re-validated and measured here, and only here.

    Args:
        planner: the planner's registry name.
        waypoints: the path the planner returned (N, 6) [rad], or None.
        planning_time_s, collision_checks: the planner's own time [s] and checks, counted before this call.
        status: what the planner claims; only a ``solved`` claim is validated. Any other
            keeps its status; a path it carries is kept as ``rejected_waypoints``.
        validate: re-validate the densified segments (the endpoints are always checked). Only a
            caller that validates the path it builds from this one itself may pass False
            (kg-hybrid's gap repair).

    Returns:
        ``solved`` with the path, its costs and the validation's time and checks; ``invalid``
        (the reason names the segment or the end) if the checker rejects it.
    """
    status = PlanStatus(status)
    common = dict(planning_time_s=planning_time_s, simplification_time_s=simplification_time_s,
                  collision_checks=collision_checks, network_calls=network_calls, repair_rounds=repair_rounds,
                  ompl_status=ompl_status)
    dof = checker.robot.dof
    path = _no_path(dof) if waypoints is None else np.asarray(waypoints, dtype=float)
    if status != PlanStatus.SOLVED or waypoints is None:
        return PlanResult(planner, status, _no_path(dof), reason=reason, rejected_waypoints=path, **common)
    t0, checks_before = time.perf_counter(), checker.checks
    if validate:
        problem = validate_path(checker, path, start, goal)
    else:
        problem = endpoint_problem(path, np.asarray(start, dtype=float), np.asarray(goal, dtype=float))
    validation = dict(validation_time_s=time.perf_counter() - t0, validation_checks=checker.checks - checks_before)
    if problem:
        return PlanResult(planner, PlanStatus.INVALID, _no_path(dof), reason=problem, rejected_waypoints=path, **validation,
                          **common)
    return PlanResult(
        planner, PlanStatus.SOLVED, path,
        ee_path_length_m=ee_path_length(path, checker.workspace.base, robot=checker.robot),
        joint_path_length_rad=joint_path_length(path),
        repaired=tuple((int(i), int(j)) for i, j in repaired),
        **validation, **common,
    )
