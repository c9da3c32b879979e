"""One benchmark row on one problem: the paper's protocol (section V-A), validated.

Rows are planners with a stopping rule, read from the planner's registry entry (its family's contract):

- planners that need a model (``kg-a``, ``kg-b``, ...) and first-solution planners
  (``rrt``, ``rrtconnect``, ``rrtconnect-fast``) run once, up to ``max_time``, with their defaults;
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

Every row runs through the planner registry (:func:`kgp.planner.registry.make_planner`),
neural or OMPL, so every returned path was re-validated (exact ends, densified
segments collision-free) and measured by the same function,
:func:`kgp.contract.result.settle`, once; a row's time and checks are the
planner's, validation excluded (it is counted in the result's ``validation_*``).
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.result import PlanResult, PlanStatus
from kgp.errors import InputError
from kgp.planner.registry import entry, make_planner, needs_model, planner_names
from kgp.robot.metrics import ee_path_length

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
    def needs_model(self) -> bool:
        """Whether the row's planner is built with the network (it then runs before the margin rows: their reference)."""
        return needs_model(self.planner)

    @classmethod
    def parse(cls, label: str) -> Row:
        match = re.fullmatch(r"(.+)@([0-9.]+)%", label)
        return cls(match.group(1), float(match.group(2)) / 100) if match else cls(label)


def margin_planner(name: str) -> bool:
    """Whether ``name`` runs under the margin rule: the anytime planners (their solve stopped once within the
    target: they must take OMPL's hooks) and BFMT* (re-run with more samples)."""
    chosen = entry(name)
    return name == "bfmt" or (chosen.anytime and chosen.family.stoppable)


def make_rows(planners: list[str], against: list[str], margins: list[float]) -> list[Row]:
    """The rows of a benchmark: the planners that need a model, then the baselines (one row per margin where it applies)."""
    known = planner_names()
    for name in [*planners, *against]:
        if name not in known:
            raise InputError(f"unknown planner {name!r}; allowed: {', '.join(known)}")
    for name in planners:
        if not needs_model(name):
            raise InputError(f"--planners takes neural planners ({', '.join(planner_names(needs_model=True))}); "
                             f"put {name!r} in --against")
    for name in against:
        if needs_model(name):
            raise InputError(f"--against takes classical planners ({', '.join(planner_names(needs_model=False))}); "
                             f"put {name!r} in --planners")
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
    """What one row did on one problem: the planner's result under the row's rule.

    The path, its costs, times and counts are the result's (``attempt.result.planning_time_s`` ...);
    the row's rule adds its status and reason.

    Attributes:
        result: the planner's :class:`~kgp.contract.result.PlanResult` (for BFMT* re-runs: the last
            run's path and status, times and checks summed over every run).
        attempts: solves run (BFMT* re-runs; 1 otherwise).
        target_cost_m: the cost a margin row had to reach [m] (NaN for other rows).
        over_margin: a valid path was found but its cost stayed above the target.
    """

    result: PlanResult
    attempts: int = 1
    target_cost_m: float = math.nan
    over_margin: bool = False

    @property
    def status(self) -> str:
        """``solved``, ``over-margin``, or the planner's failure status."""
        return OVER_MARGIN if self.over_margin else str(self.result.status)

    @property
    def success(self) -> bool:
        return self.status == PlanStatus.SOLVED

    @property
    def reason(self) -> str:
        if self.over_margin:
            return f"best path {self.result.ee_path_length_m:.3f} m is above the target {self.target_cost_m:.3f} m"
        return self.result.reason or ("" if self.result.success else str(self.result.status))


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
        from ompl import base as ob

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
        ee = ee_path_length(path, self.checker.workspace.base, robot=self.checker.robot)
        self.measured.append((cost, ee))
        return ee <= self.target


def _anytime_to_target(planner, checker, start, goal, target, max_time) -> tuple[PlanResult, int]:
    watch = _BestPathWatch(checker, target)
    return planner.plan(checker, start, goal, time_limit=max_time, stop=watch, configure=watch.configure), 1


def _bfmt_to_target(planner, checker, start, goal, target, max_time) -> tuple[PlanResult, int]:
    started = time.perf_counter()
    samples, runs = BFMT_FIRST_SAMPLES, []
    while True:
        left = max_time - (time.perf_counter() - started)
        if left <= 0.0:
            break
        runs.append(planner.plan(checker, start, goal, time_limit=left,
                                 configure=lambda instance, n=samples: instance.setNumSamples(n)))
        if runs[-1].success and runs[-1].ee_path_length_m <= target:
            break
        samples *= BFMT_GROWTH
    if not runs:
        return PlanResult(planner.name, PlanStatus.TIMEOUT, np.zeros((0, checker.robot.dof)), 0.0, reason="time limit"), 1
    last = runs[-1]
    return dataclasses.replace(
        last,
        planning_time_s=sum(r.planning_time_s for r in runs),
        simplification_time_s=sum(r.simplification_time_s for r in runs),
        validation_time_s=sum(r.validation_time_s for r in runs),
        collision_checks=sum(r.collision_checks for r in runs),
        validation_checks=sum(r.validation_checks for r in runs),
    ), len(runs)


def run_row(row: Row, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, max_time: float,
            reference_cost: float = math.nan, model=None, seed: int | None = None) -> Attempt:
    """Run ``row`` on one problem through the planner registry.

    Args:
        reference_cost: KG-Planner B's EE cost [m] on this problem (or the
            fallback reference); margin rows need it. NaN: no cost rule, any valid path counts.
        model: the network (the rows that need one; the others ignore it).
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    target = (1.0 + row.margin) * reference_cost if row.margin is not None else math.nan
    rule = row.margin is not None and math.isfinite(target)
    # every row with its planner's defaults: the raw path (one simplify default for every family), the
    # *-simplify pipelines simplified (that is what those planners are)
    planner = make_planner(row.planner, model=model)
    attempts = 1
    if row.margin is None:
        result = planner.plan(checker, start, goal, time_limit=max_time, seed=seed)
    elif row.planner == "bfmt":
        result, attempts = _bfmt_to_target(planner, checker, start, goal, target if rule else math.inf, max_time)
    else:
        result, attempts = _anytime_to_target(planner, checker, start, goal, target if rule else math.inf, max_time)
    over = result.success and rule and not result.ee_path_length_m <= target
    return Attempt(result, attempts, target, over)
