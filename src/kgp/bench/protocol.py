"""One benchmark row on one problem: the paper's protocol (section V-A), validated.

Rows are planners with a stopping rule:

- neural planners (``kg-a``, ``kg-b``, ...) and first-solution planners
  (``rrt``, ``rrtconnect``) run once, up to ``max_time``;
- margin rows (``rrtstar@10%``, ``bfmt@30%``, ...) must reach an EE path cost
  [m] of at most ``(1 + margin) * reference`` (the reference is KG-Planner B's
  cost on the same problem) within ``max_time``; a run with no solution by
  then, or only one above the target, fails (status ``over-margin``). A path
  cheaper than the reference is within the margin: the rule bounds cost from
  above, as the paper's means (RRT* 1.078 m against KG-B's 1.023 m) imply.

How the cost check is done (the time of every step is counted):

- anytime planners (RRT*, Informed RRT*, BIT*): a termination condition polled
  during the solve. OMPL's ``bestCost()`` is a joint-space length, so whenever
  it improves the poll rebuilds the current best path from the planner's tree
  (``getPlannerData``: goal vertex back to the start along incoming edges) and
  measures its EE cost; the solve stops as soon as that path is within the
  target. Rebuilding is throttled so that it takes at most ~10% of the solve.
- BFMT* is not anytime (its quality is fixed by its sample count): it is
  re-run from scratch with 100, 200, 400, ... samples until a path is within
  the target or the time is spent; every attempt's time and checks count.

Every returned path is re-validated here (exact ends, densified segments
collision-free) and its costs re-measured; planners' own numbers are not trusted.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.metrics import ee_path_length, joint_path_length
from kgp.oracle.planners import PLANNERS, plan_ompl, validate_path
from kgp.planner.base import is_neural, make_planner, planner_names

#: Status of a margin row whose best path stayed above the target cost.
OVER_MARGIN = "over-margin"
#: BFMT* sample counts start here and double.
BFMT_FIRST_SAMPLES = 100
BFMT_GROWTH = 2
#: Largest share of an anytime solve spent rebuilding the best path for the cost check.
POLL_SHARE = 0.1


@dataclass(frozen=True)
class Row:
    """A benchmark row: a planner and, for margin rows, its cost margin.

    Attributes:
        planner: registry name (``kg-b``, ``rrtstar``, ``bfmt`` ...).
        margin: fraction above the reference cost that still counts (None: no cost rule).
    """

    planner: str
    margin: float | None = None

    @property
    def label(self) -> str:
        """``kg-b``, ``rrt``, ``rrtstar@10%``, ``bfmt@30%``."""
        if self.margin is None:
            return self.planner
        return f"{self.planner}@{self.margin * 100:g}%"

    @property
    def neural(self) -> bool:
        return is_neural(self.planner)

    @classmethod
    def parse(cls, label: str) -> "Row":
        match = re.fullmatch(r"(.+)@([0-9.]+)%", label)
        return cls(match.group(1), float(match.group(2)) / 100) if match else cls(label)


def margin_planner(name: str) -> bool:
    """Whether ``name`` runs under the margin rule: the anytime OMPL planners and BFMT*."""
    return name == "bfmt" or (name in PLANNERS and PLANNERS[name].anytime)


def make_rows(planners: list[str], against: list[str], margins: list[float]) -> list[Row]:
    """The rows of a benchmark: neural planners, then the baselines (one row per margin where it applies)."""
    known = planner_names()
    for name in [*planners, *against]:
        if name not in known:
            raise InputError(f"unknown planner {name!r}; allowed: {', '.join(known)}")
    for name in planners:
        if not is_neural(name):
            raise InputError(f"--planners takes neural planners ({', '.join(planner_names(True))}); put {name!r} in --against")
    for name in against:
        if is_neural(name):
            raise InputError(f"--against takes OMPL planners ({', '.join(planner_names(False))}); put {name!r} in --planners")
    for m in margins:
        if not (m > 0 and math.isfinite(m)):
            raise InputError(f"margins must be positive fractions (0.1 = 10%), got {m}")
    rows = [Row(name) for name in dict.fromkeys(planners)]
    for name in dict.fromkeys(against):
        if margin_planner(name):
            if not margins:
                raise InputError(f"{name} runs under the margin rule and needs --margins")
            rows.extend(Row(name, float(m)) for m in dict.fromkeys(margins))
        else:
            rows.append(Row(name))
    if not rows:
        raise InputError("no planners to benchmark")
    return rows


@dataclass(frozen=True)
class Attempt:
    """What one row did on one problem, after the benchmark's own validation.

    Attributes:
        status: ``solved``, ``over-margin``, or the planner's failure status.
        waypoints: the validated path [rad], (N, 6); (0, 6) unless a path was returned and is valid.
        planning_time_s: wall-clock time of the row on the problem [s], every attempt included.
        ee_path_length_m: flange path length [m] measured here (NaN without a valid path).
        joint_path_length_rad: joint-space length [rad] measured here.
        collision_checks: configurations checked while planning (validation here excluded).
        network_calls: forward passes of the network (neural rows).
        attempts: solves run (BFMT* re-runs; 1 otherwise).
        target_cost_m: the cost a margin row had to reach [m] (NaN for other rows).
        reason: why it failed (empty when solved).
    """

    status: str
    waypoints: np.ndarray
    planning_time_s: float
    ee_path_length_m: float = math.nan
    joint_path_length_rad: float = math.nan
    collision_checks: int = 0
    network_calls: int = 0
    attempts: int = 1
    target_cost_m: float = math.nan
    reason: str = ""

    @property
    def success(self) -> bool:
        return self.status == "solved"


def validated(checker: CollisionChecker, status: str, waypoints, start, goal, reason: str = "") -> tuple[str, np.ndarray, float, float, str]:
    """Re-check a planner's claim: (status, waypoints, ee cost [m], joint cost [rad], reason).

    A path claimed ``solved`` that misses an end or collides anywhere along its
    densified segments becomes ``invalid``; unsolved claims keep their status.
    """
    empty = np.zeros((0, 6))
    if status != "solved":
        return status, empty, math.nan, math.nan, reason or status
    waypoints = np.asarray(waypoints, dtype=float)
    problem = validate_path(checker, waypoints, np.asarray(start, float), np.asarray(goal, float))
    if problem:
        return "invalid", empty, math.nan, math.nan, f"rejected by the benchmark: {problem}"
    return "solved", waypoints, ee_path_length(waypoints, checker.workspace.base), joint_path_length(waypoints), ""


# -- anytime planners: the cost check polled during the solve ------------------------
class _BestPathWatch:
    """A termination condition: true once the planner's current best path is within ``target`` [m]."""

    def __init__(self, checker: CollisionChecker, target: float) -> None:
        self.checker = checker
        self.target = target
        self.instance = None
        self.last_cost = math.inf
        self.next_allowed = 0.0
        self.measured: list[tuple[float, float]] = []  # (joint cost, ee cost) of every measured best path

    def configure(self, instance) -> None:
        self.instance = instance

    def best_path(self) -> np.ndarray | None:
        from ompl import base as ob  # noqa: PLC0415

        data = ob.PlannerData(self.instance.getSpaceInformation())
        self.instance.getPlannerData(data)
        if not data.numGoalVertices():
            return None
        vertex, states, seen = data.getGoalIndex(0), [], set()
        dof = self.checker.robot.dof
        while vertex not in seen:
            seen.add(vertex)
            state = data.getVertex(vertex).getState()
            states.append([state[i] for i in range(dof)])
            if data.isStartVertex(vertex):
                return np.array(states[::-1])
            parents = data.getIncomingEdges(vertex)
            if not parents:
                return None
            vertex = parents[0]
        return None

    def __call__(self) -> bool:
        if self.instance is None:
            return False
        cost = self.instance.bestCost().value()
        if not (math.isfinite(cost) and cost < self.last_cost):
            return False
        now = time.perf_counter()
        if now < self.next_allowed:
            return False  # measured recently; the next poll after the pause sees the improvement
        path = self.best_path()
        spent = time.perf_counter() - now
        self.next_allowed = now + spent / POLL_SHARE
        self.last_cost = cost
        if path is None or len(path) < 2:
            return False
        ee = ee_path_length(path, self.checker.workspace.base)
        self.measured.append((cost, ee))
        return ee <= self.target


def _anytime_to_target(checker, name, start, goal, target, max_time) -> tuple[Any, int]:
    watch = _BestPathWatch(checker, target)
    raw = plan_ompl(checker, start, goal, planner=name, time_limit=max_time, simplify=False,
                    stop=watch, configure=watch.configure)
    return raw, 1


def _bfmt_to_target(checker, start, goal, target, max_time) -> tuple[Any, int]:
    started = time.perf_counter()
    samples, attempts, raw = BFMT_FIRST_SAMPLES, 0, None
    while True:
        left = max_time - (time.perf_counter() - started)
        if left <= 0.0:
            break
        attempts += 1
        raw = plan_ompl(checker, start, goal, planner="bfmt", time_limit=left, simplify=False,
                        configure=lambda planner, n=samples: planner.setNumSamples(n))
        if raw.success and raw.cost_ee_m <= target:
            break
        samples *= BFMT_GROWTH
    return raw, max(attempts, 1)


def run_row(row: Row, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, max_time: float,
            reference_cost: float = math.nan, model=None, seed: int | None = None) -> Attempt:
    """Run ``row`` on one problem and validate what it returns.

    Args:
        reference_cost: KG-Planner B's EE cost [m] on this problem (or the
            fallback reference); margin rows need it. NaN: no cost rule, any valid path counts.
        model: the network (neural rows).
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    checks_before = checker.checks
    target = (1.0 + row.margin) * reference_cost if row.margin is not None else math.nan
    rule = row.margin is not None and math.isfinite(target)
    t0 = time.perf_counter()
    calls, attempts = 0, 1
    if row.neural:
        result = make_planner(row.planner, model=model).plan(checker, start, goal, time_limit=max_time, seed=seed)
        status, waypoints, reason, calls = result.status, result.waypoints, result.reason, result.network_calls
    elif row.margin is not None:
        if row.planner == "bfmt":
            raw, attempts = _bfmt_to_target(checker, start, goal, target if rule else math.inf, max_time)
        else:
            raw, attempts = _anytime_to_target(checker, row.planner, start, goal, target if rule else math.inf, max_time)
        status, waypoints, reason = raw.status, raw.waypoints, raw.reason
    else:
        raw = plan_ompl(checker, start, goal, planner=row.planner, time_limit=max_time, simplify=False)
        status, waypoints, reason = raw.status, raw.waypoints, raw.reason
    elapsed = time.perf_counter() - t0
    checks = checker.checks - checks_before
    status, waypoints, ee, joint, reason = validated(checker, status, waypoints, start, goal, reason)
    if status == "solved" and rule and not ee <= target:
        status, reason = OVER_MARGIN, f"best path {ee:.3f} m is above the target {target:.3f} m"
    return Attempt(status, waypoints, elapsed, ee, joint, checks, calls, attempts, target, reason)
