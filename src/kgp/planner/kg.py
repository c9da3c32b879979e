"""KG-Planner A and B (paper section IV-D, Algorithm 1), with repair, and named variants.

- ``kg-a``: single-directional. From the start, predict the next configuration
  toward the goal, accept it if it and the motion to it are collision-free
  (else repair it, :mod:`kgp.planner.repair`), then try the straight motion to
  the goal; fail when a prediction cannot be repaired or the step budget is spent.
- ``kg-b``: bi-directional. First the straight start-goal motion; then each
  iteration predicts both frontiers' next configurations in one batched network
  call; an infeasible prediction (state or motion from the previous frontier)
  is repaired (both branches' candidates in one projection); both branches
  must advance, and the "virtual interpolation" between the two new frontiers
  is checked; on success the branches are stitched, contracted and, when a step
  was repaired, shortened by a few seeded shortcuts (:mod:`kgp.planner.shorten`).
- ``kg-a-paper``, ``kg-b-paper``: the paper's planners exactly as written: an
  infeasible prediction ends the query as a failure (``return {}``), step
  budget 50. They keep the paper's figures reproducible beside the repaired ones.
- ``kg-b-lsc``: ``kg-b`` with lazy states contraction (MPNet) only: drop
  every waypoint whose neighbours connect directly; no shortcuts.
- ``kg-hybrid`` (:mod:`kgp.planner.hybrid`): bi-directional expansion that keeps
  a branch's feasible prediction even when the other branch's is not (with a
  small repair budget); if the branches have not met, the gap between the
  frontiers is closed by a second neural attempt (the other targeting mode) and
  then by RRTConnect for that stretch only (rrtconnect-fast by default, OMPL's with ``gap="ompl"``); then lazy states contraction.

No planner here calls OMPL; only ``kg-hybrid`` with ``gap="ompl"`` (or on a checker without kernels) does.

Targets: each branch aims at the fixed goal/start (``fixed``, the default) or
at the other branch's frontier (``frontier``, as in MPNet). With the shipped
clearance-trained model ``fixed`` solves more (55.1% vs 51.5% of the 960 test
problems, kg-hybrid 100% either way); with the earlier imitation-only model
``frontier`` did (18.1% vs 16.0%). See docs/results.md.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.query import TIME_LIMIT, Claim, Query, plan_query
from kgp.contract.result import PlanResult, PlanStatus
from kgp.errors import InputError
from kgp.planner.repair import Projector, RepairOptions, repair
from kgp.planner.retreat import second_attempt
from kgp.planner.shorten import contract, shortcut

SOLVED, FAILED, TIMEOUT = PlanStatus.SOLVED, PlanStatus.FAILED, PlanStatus.TIMEOUT

TARGET_MODES = ("frontier", "fixed")
#: How ``kg-b`` shortens its path: not at all (Algorithm 1), contraction, or contraction plus
#: shortcuts after a repaired step (see :mod:`kgp.planner.shorten`).
SHORTEN_MODES = ("none", "contract", "shortcut")
#: Who closes ``kg-hybrid``'s gap: OMPL's RRTConnect, or rrtconnect-fast (:mod:`kgp.planner.rrtconnect`).
GAP_PLANNERS = ("ompl", "fast")
#: kg-b's tool-axis retreat [m] for its searches after a failed one (:mod:`kgp.planner.retreat`: six searches
#: between ends moved back along the tool's axis, or a cone about it where that is blocked, then up, in or down), by
#: measurement (docs/results.md, issue #21, kg-general, kg-b-fast): the scene families' 1,000 held-out task queries
#: 76.2% -> 96.0% (one retreat of 0.2 m: 85.4%, 0.3 m: 86.0%, 0.45 m: 85.8%, 0.6 m: 84.8%), two validation draws
#: 72.1% -> 94.3% and 93.9% (the fifth attempt's four searches) -> 96.2%, the 960 hard problems 91.6% -> 98.1%.
RETREAT_M = 0.3


@dataclass(frozen=True)
class KGOptions:
    """Knobs of the neural planners.

    Attributes:
        max_steps: the step budget delta: network iterations per query.
        targets: ``frontier`` or ``fixed`` (see the module docstring).
        repair: repair infeasible predictions (:mod:`kgp.planner.repair`) instead of
            failing at once; False is the paper's Algorithm 1 as written.
        repair_budget: planning steps per query that may be repaired.
        repair_steps: gradient steps per projection.
        repair_step_rad: the largest joint change of one gradient step [rad].
        gauss_newton: let the projection take the Gauss-Newton step where it is shorter.
        keep_branch: ``kg-b`` keeps a branch's feasible prediction when the other's stays
            infeasible after repair, instead of failing (not Algorithm 1; kg-hybrid always does).
        retarget_after: a branch that needed repair this many planning steps in a row aims at
            the other branch's frontier until a prediction is feasible as predicted (0: never).
        shorten: ``kg-b`` only: ``none``, ``contract`` or ``shortcut`` (:data:`SHORTEN_MODES`);
            10 shortcuts after a repaired step bring the flange cost of repaired paths from
            1.06x to 1.015x the oracle's for 0.45 ms median (docs/results.md).
        shortcut_attempts: shortcuts ``shortcut`` tries after a repaired step.
        retreat: the tool-axis retreat [m] of each end for the searches after a failed one
            (:mod:`kgp.planner.retreat`: six searches between ends moved out along the tool's axis, up, in
            or down); 0: none
            (the dataclass's default and the paper's planners'; ``kg-b``, ``kg-b-lsc`` and ``kg-b-fast``:
            :data:`RETREAT_M`).
        gap: ``kg-hybrid`` only: who closes the gap between the frontiers, ``ompl`` (OMPL's RRTConnect and its
            simplifier) or ``fast`` (rrtconnect-fast and kgp's shortcuts; OMPL's where the checker has no kernels).
        neural_share: ``kg-hybrid`` only: the share of the time limit, in (0, 1], its neural
            phases may use, so that RRTConnect always gets at least the rest for the gap (on a
            loaded machine the network's steps slow down, and a query whose neural phases ran
            to the limit failed with no time left for the repair).
    """

    # 75 network calls, each of which may be repaired: 91.6% of the 960 hard test problems at a
    # 0.2 s p95 of 79 ms; 100 solve 92.5% at 160 ms, 50 90.4% at 55 ms (docs/results.md)
    max_steps: int = 75
    targets: str = "fixed"
    repair: bool = True
    repair_budget: int = 75
    repair_steps: int = 12
    repair_step_rad: float = 0.05
    gauss_newton: bool = True
    keep_branch: bool = False
    retarget_after: int = 0
    neural_share: float = 0.5
    shorten: str = "shortcut"
    shortcut_attempts: int = 10
    # fast by measurement (docs/performance.md, 2026-12-25): families' held-out task queries 97.8% -> 99.8% (cage
    # 91.0% -> 99.5%), the 960 hard problems 958 / 957 of 958 either way, flange length within 0.1%
    gap: str = "fast"
    retreat: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.retreat <= 1.0:
            raise InputError(f"retreat must be a distance in [0, 1] m, got {self.retreat}")
        if self.shorten not in SHORTEN_MODES:
            raise InputError(f"shorten must be one of {', '.join(SHORTEN_MODES)}, got {self.shorten!r}")
        if self.gap not in GAP_PLANNERS:
            raise InputError(f"gap must be one of {', '.join(GAP_PLANNERS)}, got {self.gap!r}")
        if self.shortcut_attempts < 0:
            raise InputError(f"shortcut_attempts must be >= 0, got {self.shortcut_attempts}")
        if not 0.0 < self.neural_share <= 1.0:
            raise InputError(f"neural_share must be in (0, 1], got {self.neural_share}")
        if self.max_steps < 1:
            raise InputError(f"max_steps must be >= 1, got {self.max_steps}")
        if self.targets not in TARGET_MODES:
            raise InputError(f"targets must be one of {', '.join(TARGET_MODES)}, got {self.targets!r}")
        if self.repair_budget < 0:
            raise InputError(f"repair_budget must be >= 0, got {self.repair_budget}")
        _ = self.repair_options  # building it validates the projection's settings

    @property
    def repair_options(self) -> RepairOptions:
        return RepairOptions(steps=self.repair_steps, step_rad=self.repair_step_rad, gauss_newton=bool(self.gauss_newton))


def _feasible(checker: CollisionChecker, current: np.ndarray, proposal: np.ndarray, backward: bool = False) -> bool:
    """Whether ``proposal`` and the motion between it and ``current`` are valid.

    The backward branch is traversed from its new state to ``current`` in the stitched
    path, so its motion is checked in that direction: the path is then re-validated
    exactly as it was planned, even by a checker whose motion test is not symmetric.
    """
    if not checker.is_valid(proposal):
        return False
    return checker.is_motion_valid(proposal, current) if backward else checker.is_motion_valid(current, proposal)


#: ``observer(frontiers, targets, feasible, accepted)``: (B, 6) [rad], (B, 6) [rad], (B,) bool, (B,) bool.
Observer = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]


class NeuralPlanner:
    """What every neural planner shares: the options, the network's predictions, the repair, and :meth:`plan`
    (refused, the straight motion, then the planner's own search :meth:`_plan`)."""

    name = "kg"
    #: Called once per planning step, when set: the frontiers the network predicted from, the
    #: targets it aimed at, whether each prediction was feasible as predicted, and whether it
    #: was accepted (after repair, if any). A DAgger round (:mod:`kgp.dagger`) records the states
    #: the planner visits with it; planning itself never reads it.
    observer: Observer | None = None
    #: This planner's :class:`KGOptions` values where they differ from the dataclass's (the paper's planners,
    #: kg-hybrid's budgets); ``overrides`` go over them.
    defaults: ClassVar[Mapping[str, Any]] = {}

    def __init__(self, model, options: KGOptions | None = None, **overrides) -> None:
        self.model = model
        base = options or KGOptions(**self.defaults)
        self.options = KGOptions(**{**base.__dict__, **overrides}) if overrides else base
        self._corner_cache: tuple | None = None
        self._projector: Projector | None = None

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None) -> PlanResult:
        """One query from ``start`` to ``goal`` ((dof,) [rad]) within ``time_limit`` [s], in the steps every
        family shares (:func:`kgp.contract.query.plan_query`: refused ends, the time limit, settle): the
        straight motion when it is valid, else the planner's own search (:meth:`_plan`)."""
        return plan_query(self.name, checker, start, goal, time_limit, self._solve, seed)

    def _solve(self, query: Query) -> Claim:
        """The straight motion needs no network; any other query goes to :meth:`_plan`."""
        if query.checker.is_motion_valid(query.start, query.goal):
            return Claim(waypoints=np.stack([query.start, query.goal]))
        return self._plan(query)

    def _plan(self, query: Query) -> Claim:
        """The search, once the query is neither refused nor straight."""
        raise NotImplementedError

    def _repairs_left(self) -> int:
        """The repair budget of one query (0 with repair off)."""
        return self.options.repair_budget if self.options.repair else 0

    def _repair(self, checker: CollisionChecker, frontiers: np.ndarray, proposals: np.ndarray,
                feasible: np.ndarray, backward: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """:func:`kgp.planner.repair.repair` with a projector kept per checker (the boxes' arrays)."""
        return repair(checker, self._projector_of(checker), frontiers, proposals, feasible, backward)

    def _projector_of(self, checker: CollisionChecker) -> Projector:
        """The repair's projector of ``checker``'s workspace and robot, built again only when they change."""
        if self._projector is None or self._projector.workspace is not checker.workspace or self._projector.robot is not checker.robot:
            self._projector = Projector(checker, self.options.repair_options)
        return self._projector

    def _corners(self, checker: CollisionChecker) -> np.ndarray:
        # the obstacles' corners change only with the workspace: computing them
        # for every network call cost a third of a millisecond (profiled)
        cached = self._corner_cache
        if cached is None or cached[0] is not checker.workspace:
            cached = (checker.workspace, checker.workspace.corners())
            self._corner_cache = cached
        return cached[1]

    def _predict(self, checker: CollisionChecker, current: np.ndarray, target: np.ndarray) -> np.ndarray:
        corners = self._corners(checker)
        if getattr(self.model, "human_nodes", 0):
            # a model trained with the worker's arm gets its joints where they are now
            if checker.human_joints is None:
                raise InputError("this model was trained with a human arm; the workspace has none in view")
            return np.asarray(self.model.predict(current, target, corners, human=checker.human_joints), dtype=float)
        if getattr(self.model, "near", False):  # a rich-near network places the arm's links: it needs the base
            return np.asarray(self.model.predict(current, target, corners, base=checker.workspace.base), dtype=float)
        return np.asarray(self.model.predict(current, target, corners), dtype=float)


class KGPlannerA(NeuralPlanner):
    name = "kg-a"

    def _plan(self, query: Query) -> Claim:
        checker, start, goal, started, time_limit = query.checker, query.start, query.goal, query.started, query.time_limit
        path, calls, left, rounds = [start], 0, self._repairs_left(), 0
        for _ in range(self.options.max_steps):
            if time.perf_counter() - started > time_limit:
                return Claim(TIMEOUT, network_calls=calls, repair_rounds=rounds)
            proposal = self._predict(checker, path[-1][None], goal[None])[0]
            calls += 1
            ok = plain = _feasible(checker, path[-1], proposal)
            if not ok and rounds < left and time.perf_counter() - started < time_limit:
                rounds += 1
                states, fixed = self._repair(checker, path[-1][None], proposal[None], np.zeros(1, dtype=bool))
                ok, proposal = bool(fixed[0]), states[0]
            if self.observer is not None:
                self.observer(path[-1][None], goal[None], np.array([plain]), np.array([ok]))
            if not ok:
                return Claim(FAILED, reason=f"infeasible prediction at step {calls}", network_calls=calls,
                             repair_rounds=rounds)
            path.append(proposal)
            if checker.is_motion_valid(proposal, goal):
                path.append(goal)
                return Claim(waypoints=np.stack(path), network_calls=calls, repair_rounds=rounds)
        return Claim(FAILED, reason="step budget spent", network_calls=calls, repair_rounds=rounds)


#: Which rows of a bi-directional step belong to the backward branch.
_BACKWARD = np.array([False, True])


@dataclass
class Tally:
    """What a query spent: network calls and repaired planning steps (of ``budget``)."""

    budget: int
    calls: int = 0
    rounds: int = 0
    #: consecutive planning steps each branch (forward, backward) needed repair
    streak: np.ndarray = field(default_factory=lambda: np.zeros(2, dtype=int))


def bidirectional(planner: NeuralPlanner, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, started: float,
                  time_limit: float, targets: str, strict: bool, max_steps: int, tally: Tally):
    """Grow both branches; returns (forward, backward, connected, reason); counts into ``tally``."""
    forward, backward = [start], [goal]
    for _ in range(max_steps):
        if time.perf_counter() - started > time_limit:
            return forward, backward, False, TIME_LIMIT
        qa, qb = forward[-1], backward[-1]
        frontiers = np.stack([qa, qb])
        aims = np.stack([qb, qa]) if targets == "frontier" else np.stack([goal, start])
        retarget = planner.options.retarget_after
        if retarget:
            # a branch repaired again and again slides along a box it keeps aiming through:
            # aim it at the other branch's frontier instead
            for row, other in ((0, qb), (1, qa)):
                if tally.streak[row] >= retarget:
                    aims[row] = other
        proposal = planner._predict(checker, frontiers, aims)
        tally.calls += 1
        # a repair costs milliseconds: none once the time limit has passed
        can_repair = tally.rounds < tally.budget and time.perf_counter() - started < time_limit
        ok_a = _feasible(checker, qa, proposal[0])
        # Algorithm 1 without repair ends here when the forward branch fails: skip the backward check
        ok_b = (ok_a or not strict or can_repair) and _feasible(checker, qb, proposal[1], backward=True)
        plain = np.array([ok_a, ok_b])
        if not plain.all() and can_repair:
            tally.rounds += 1
            proposal, fixed = planner._repair(checker, frontiers, proposal, plain, backward=_BACKWARD)
            ok_a, ok_b = bool(fixed[0]), bool(fixed[1])
        tally.streak = np.where(plain, 0, tally.streak + 1)
        if planner.observer is not None:
            planner.observer(frontiers, aims, plain, np.array([ok_a, ok_b]))
        if strict and not (ok_a and ok_b):
            return forward, backward, False, f"infeasible prediction at step {tally.calls}"
        if not (ok_a or ok_b):
            return forward, backward, False, f"both branches stalled at step {tally.calls}"
        if ok_a:
            forward.append(proposal[0])
        if ok_b:
            backward.append(proposal[1])
        if checker.is_motion_valid(forward[-1], backward[-1]):
            return forward, backward, True, ""
    return forward, backward, False, "step budget spent"


class KGPlannerB(NeuralPlanner):
    name = "kg-b"
    defaults = {"retreat": RETREAT_M}

    def _plan(self, query: Query) -> Claim:
        """The search (:meth:`_search`), again between the moved ends where it failed and
        :attr:`KGOptions.retreat` asks (:func:`kgp.planner.retreat.second_attempt`)."""
        return second_attempt(query, self._search(query), self.options.retreat, self._search)

    def _search(self, query: Query) -> Claim:
        """Algorithm 1's two branches from ``query``'s ends, with repair, then shortened."""
        checker, tally = query.checker, Tally(self._repairs_left())
        forward, backward, connected, reason = bidirectional(
            self, checker, query.start, query.goal, query.started, query.time_limit, self.options.targets,
            strict=not self.options.keep_branch, max_steps=self.options.max_steps, tally=tally,
        )
        if not connected:
            status = TIMEOUT if reason == TIME_LIMIT else FAILED
            return Claim(status, reason=reason, network_calls=tally.calls, repair_rounds=tally.rounds)
        path = np.stack(forward + backward[::-1])
        t0 = time.perf_counter()
        path = self._shorten(checker, path, tally.rounds, query.seed, deadline=query.deadline)
        return Claim(waypoints=path, network_calls=tally.calls, repair_rounds=tally.rounds,
                     simplification_time_s=time.perf_counter() - t0)


    def _shorten(self, checker: CollisionChecker, path: np.ndarray, repaired_steps: int, seed: int | None,
                 deadline: float) -> np.ndarray:
        """``path`` shortened as :attr:`KGOptions.shorten` says; shortcuts only after a repaired step."""
        mode = self.options.shorten
        if mode == "none":
            return path
        path = contract(checker, path, deadline=deadline)
        if mode == "shortcut" and repaired_steps and self.options.shortcut_attempts:
            path = shortcut(checker, path, self.options.shortcut_attempts, seed=seed or 0, deadline=deadline)
            path = contract(checker, path, deadline=deadline)
        return path


class KGPlannerBContracted(KGPlannerB):
    """kg-b with lazy states contraction only: no shortcuts after a repaired step."""

    name = "kg-b-lsc"
    defaults = {**KGPlannerB.defaults, "shorten": "contract"}


#: The step budget delta the paper's planners were measured with before repair (docs/results.md).
PAPER_STEPS = 50


class KGPlannerAPaper(KGPlannerA):
    """KG-Planner A exactly as the paper describes it: the first infeasible prediction ends the query."""

    name = "kg-a-paper"
    defaults = {"repair": False, "max_steps": PAPER_STEPS}


class KGPlannerBPaper(KGPlannerB):
    """Algorithm 1 exactly as written: the first infeasible prediction ends the query, the path is not shortened."""

    name = "kg-b-paper"
    defaults = {"repair": False, "max_steps": PAPER_STEPS, "shorten": "none"}
