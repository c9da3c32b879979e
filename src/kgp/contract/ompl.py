"""OMPL's geometric planners in a collision-checked joint space: the one module that talks to OMPL.

Every stage that runs an OMPL planner (the oracle, the planner baselines, the
benchmark, kg-hybrid's gap repair) goes through :func:`plan_ompl`, so all of
them see the same state space, the same validity checking and the same
definition of success (:func:`kgp.contract.result.settle`).

Validity is the :class:`~kgp.collision.CollisionChecker`'s (its backend, the
fast exact one by default): OMPL calls the checker for single states, and a
Python motion validator hands every straight motion, whole, to
:meth:`CollisionChecker.is_motion_valid` (one batched call), which checks it at the
checker's resolution (0.01 rad of the largest joint change by default). OMPL's
own discrete motion validator is not used: its resolution is a fraction of the
space's extent measured in Euclidean distance (``0.01`` would mean 0.154 rad
here), which would not match the checker that re-validates the stored paths.

A solve counts as ``solved`` only when OMPL reports an exact solution, the
path starts exactly at the start and ends exactly at the goal, and the
checker re-validates every densified segment. Anything else keeps its status
(``approximate``, ``failed``, ``invalid``) and is never passed off as a success.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.convergence import Convergence, ConvergenceWatch
from kgp.contract.query import Claim, Query, plan_query
from kgp.contract.result import PlanResult, PlanStatus
from kgp.errors import InputError

log = logging.getLogger(__name__)

#: Every status an OMPL solve may end with.
STATUSES = (PlanStatus.SOLVED, PlanStatus.APPROXIMATE, PlanStatus.TIMEOUT, PlanStatus.FAILED, PlanStatus.INVALID,
            PlanStatus.REFUSED)

_ompl_ready = False


def _log_level(ou):
    """OMPL's console logging: none (kgp reports every outcome itself, as a status and a reason; OMPL's
    own "Error: ... at line 322 in BFMT.cpp" lines only confused), warnings with ``KGP_DEBUG=1``."""
    return ou.LogLevel.LOG_WARN if os.environ.get("KGP_DEBUG", "") not in ("", "0") else ou.LogLevel.LOG_NONE


def import_ompl():
    """Import OMPL once, with its console logging off (:func:`_log_level`)."""
    global _ompl_ready
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou  # heavy, optional at import

    if not _ompl_ready:
        ou.setLogLevel(_log_level(ou))
        _ompl_ready = True
    return ob, og


_seeded = False


def seed_ompl(seed: int) -> None:
    """Seed OMPL's random generator for this process (once: OMPL accepts a seed only before its first use)."""
    global _seeded
    if _seeded:
        return
    from ompl import util as ou

    import_ompl()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)  # a second seed in one process would log an error; it is harmless
    ou.RNG.setSeed(int(seed) % (2**31) or 1)
    ou.setLogLevel(_log_level(ou))
    _seeded = True


@dataclass(frozen=True)
class PlannerSpec:
    """A registered OMPL planner.

    Attributes:
        name: registry key (``rrtstar``, ...).
        ompl_class: the ``ompl.geometric`` class name it builds.
        anytime: whether more time keeps improving the path (RRT*, BIT*, ...).
        description: one line for ``--help`` texts and docs.
    """

    name: str
    ompl_class: str
    anytime: bool
    description: str

    def create(self, space_information):
        """A fresh planner instance on ``space_information``."""
        _, og = import_ompl()
        return getattr(og, self.ompl_class)(space_information)


#: Planner name -> spec. Later stages pick OMPL planners from here by name.
PLANNERS: dict[str, PlannerSpec] = {
    spec.name: spec
    for spec in (
        PlannerSpec("rrtstar", "RRTstar", True, "RRT* (Karaman & Frazzoli 2011), the oracle"),
        PlannerSpec("rrt", "RRT", False, "RRT (LaValle 1998): first path found"),
        PlannerSpec("rrtconnect", "RRTConnect", False, "bidirectional RRT-Connect: first path found"),
        PlannerSpec("bfmt", "BFMT", False, "bidirectional FMT* (Starek et al. 2015), fixed sample batch"),
        PlannerSpec("bitstar", "BITstar", True, "BIT* (Gammell et al. 2015)"),
        PlannerSpec("informed-rrtstar", "InformedRRTstar", True, "Informed RRT* (Gammell et al. 2014)"),
    )
}


def get_planner(name: str) -> PlannerSpec:
    """The registered planner called ``name``, or InputError listing the allowed names."""
    try:
        return PLANNERS[name]
    except KeyError:
        raise InputError(f"unknown planner {name!r}; allowed: {', '.join(PLANNERS)}") from None


@dataclass
class _Space:
    """An OMPL SimpleSetup bound to one checker; rebuilt per solve (cheap) so solves stay independent.

    ``deadline`` (a ``time.perf_counter()`` value, or None): past it every state
    and motion check answers *invalid*. OMPL polls its termination condition only
    between iterations, and one RRTConnect iteration (a greedy connect of many
    long motions) can take far longer than a re-planning budget; refusing
    further checks makes it unwind at once. Answering invalid is conservative:
    a path found still only uses motions that were checked and valid.
    """

    checker: CollisionChecker
    setup: object = field(init=False)
    space: object = field(init=False)
    deadline: float | None = None

    def __post_init__(self) -> None:
        ob, og = import_ompl()
        robot = self.checker.robot
        space = ob.RealVectorStateSpace(robot.dof)
        bounds = ob.RealVectorBounds(robot.dof)
        for i in range(robot.dof):
            bounds.setLow(i, float(robot.lower[i]))
            bounds.setHigh(i, float(robot.upper[i]))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        checker = self.checker
        dof = robot.dof
        bound = self

        def late() -> bool:
            return bound.deadline is not None and time.perf_counter() > bound.deadline

        def state_valid(state) -> bool:
            return not late() and checker.is_valid([state[i] for i in range(dof)])

        setup.setStateValidityChecker(state_valid)
        si = setup.getSpaceInformation()

        class _CheckerMotionValidator(ob.MotionValidator):
            def checkMotion(self, s1, s2, *last_valid) -> bool:  # noqa: N802 - OMPL's name
                return not late() and checker.is_motion_valid([s1[i] for i in range(dof)], [s2[i] for i in range(dof)])

        # Keep a Python reference: OMPL holds the validator through a shared pointer.
        self._validator = _CheckerMotionValidator(si)
        si.setMotionValidator(self._validator)
        self.space = space
        self.setup = setup

    def state(self, q: np.ndarray):
        s = self.space.allocState()
        for i, value in enumerate(q):
            s[i] = float(value)
        return s


def _path_array(path, dof: int) -> np.ndarray:
    states = path.getStates()
    if not states:
        return np.zeros((0, dof))
    return np.array([[s[i] for i in range(dof)] for s in states], dtype=float)


def _prepared(checker: CollisionChecker, spec: PlannerSpec, start: np.ndarray, goal: np.ndarray,
              configure: Callable[[object], None] | None) -> _Space:
    """A fresh space for ``checker`` holding the query and a new ``spec`` planner, configured."""
    bound = _Space(checker)
    setup = bound.setup
    setup.setStartAndGoalStates(bound.state(start), bound.state(goal))
    instance = spec.create(setup.getSpaceInformation())
    if configure is not None:
        configure(instance)
    setup.setPlanner(instance)
    return bound


def _with_watch(watch: ConvergenceWatch, stop: Callable[[], bool] | None,
                configure: Callable[[object], None] | None) -> tuple[Callable[[], bool], Callable[[object], None]]:
    """``stop`` and ``configure`` with ``watch`` added: either condition ends the solve; both hooks see the planner."""

    def either() -> bool:
        return watch() or (stop is not None and bool(stop()))

    def both(instance) -> None:
        watch.configure(instance)
        if configure is not None:
            configure(instance)

    return (watch if stop is None else either), both


def _simplify(setup, budget: float) -> float:
    """Shorten the solution path for at most ``budget`` [s]; the seconds it took."""
    if budget <= 0:  # OMPL reads a duration of 0 as "no limit" (simplifyMax): no time left means none
        return 0.0
    t0 = time.perf_counter()
    setup.simplifySolution(budget)
    return time.perf_counter() - t0


def _solve(bound: _Space, time_limit: float, stop: Callable[[], bool] | None, within_limit: bool) -> tuple[float, str, bool]:
    """Run the prepared planner until ``time_limit`` [s] or ``stop``; (its wall time [s], OMPL's status, whether
    the time limit is over).

    OMPL says ``Timeout`` for every solve that ends without a path, also when ``stop`` ended it or BFMT* spent
    its sample batch early; asking the timed condition itself tells a time limit from a planner that gave up.
    """
    ob, _ = import_ompl()
    timed = ob.timedPlannerTerminationCondition(float(time_limit))
    condition = timed if stop is None else ob.plannerOrTerminationCondition(timed, ob.PlannerTerminationCondition(stop))
    t0 = time.perf_counter()
    if within_limit:
        bound.deadline = t0 + time_limit
    status = bound.setup.solve(condition)
    return time.perf_counter() - t0, status.asString() if hasattr(status, "asString") else str(status), bool(timed.eval())


def plan_ompl(
    checker: CollisionChecker,
    start: np.ndarray,
    goal: np.ndarray,
    planner: str = "rrtstar",
    time_limit: float = 1.0,
    simplify: bool = False,
    stop: Callable[[], bool] | None = None,
    configure: Callable[[object], None] | None = None,
    simplify_time: float | None = None,
    within_limit: bool = False,
    validate: bool = True,
    converge: Convergence | ConvergenceWatch | None = None,
) -> PlanResult:
    """Plan from ``start`` to ``goal`` (both (6,) [rad]) with a registered OMPL planner.

    Args:
        checker: validity of states and motions (its resolution is used for motions).
        planner: a key of :data:`PLANNERS`.
        time_limit: wall-clock budget of the solve [s]; anytime planners use all of it
            unless ``stop`` or ``converge`` ends the solve sooner.
        simplify: run OMPL's path simplification afterwards (as MoveIt does); off by default, as for every
            planner (the oracle's settings, DAgger's labels and the benchmark's reference run ask for it).
        stop: polled during the solve; returning True ends it early (e.g. when
            an anytime planner's best cost reaches a target).
        configure: called with the fresh OMPL planner before solving (e.g.
            ``lambda p: p.setNumSamples(2000)`` for BFMT*).
        simplify_time: budget of the simplification [s] (default: ``time_limit``);
            0 or less: none.
        within_limit: the whole call keeps to ``time_limit`` (the planner interface's
            meaning of a time limit; the oracle gives solve and simplification their
            own): the simplification gets at most what the solve left, and checks
            past the deadline answer invalid so that neither runs over (see
            :class:`_Space`).
        validate: re-validate the path (densified) before calling it solved. Only a
            caller that validates the path it builds from this one end to end itself
            (kg-hybrid's repair) may pass False; its endpoints are still checked.
        converge: end an anytime planner's solve once its best cost has converged
            (:class:`~kgp.contract.convergence.Convergence`; ``time_limit`` stays the upper
            bound), beside any ``stop``. A :class:`~kgp.contract.convergence.ConvergenceWatch`
            instead of a rule is used as it is, so the caller can read how the solve went.
            InputError for a planner that is not anytime.

    Returns:
        A :class:`PlanResult`; its status is ``solved`` only for an exact,
        re-validated path that starts at ``start`` and ends at ``goal`` exactly.
    """
    spec = get_planner(planner)

    def solve(query: Query) -> Claim:
        return _solve_query(query, spec, simplify, stop, configure, simplify_time, within_limit, validate, converge)

    result = plan_query(planner, checker, start, goal, time_limit, solve)
    if result.status == PlanStatus.INVALID:
        log.warning("planner %s returned an invalid path: %s", planner, result.reason)
    return result


def _solve_query(query: Query, spec: PlannerSpec, simplify: bool, stop: Callable[[], bool] | None,
                 configure: Callable[[object], None] | None, simplify_time: float | None, within_limit: bool,
                 validate: bool, converge: Convergence | ConvergenceWatch | None) -> Claim:
    """:func:`plan_ompl`'s solve of a query whose ends are valid: OMPL's status as the planning statuses say it
    (docs/formats.md, "Planning statuses"); the planning time is the solve's and the simplification's."""
    if converge is not None:
        if not spec.anytime:
            raise InputError(f"a convergence stop needs an anytime planner "
                             f"({', '.join(n for n, p in PLANNERS.items() if p.anytime)}); {spec.name} stops at its first solution")
        stop, configure = _with_watch(converge if isinstance(converge, ConvergenceWatch) else converge.watch(), stop, configure)
    bound = _prepared(query.checker, spec, query.start, query.goal, configure)
    setup, dof = bound.setup, query.checker.robot.dof
    time_limit = query.time_limit
    solve_time, ompl_status, ran_out = _solve(bound, time_limit, stop, within_limit)

    def claim(state: PlanStatus, waypoints: np.ndarray | None, simplified: float = 0.0, reason: str = "") -> Claim:
        return Claim(state, waypoints, reason=reason, planning_time_s=solve_time + simplified,
                     simplification_time_s=simplified, ompl_status=ompl_status, validate=validate)

    if not setup.haveSolutionPath():
        if ran_out:
            return claim(PlanStatus.TIMEOUT, None)
        return claim(PlanStatus.FAILED, None, reason=f"no path: the solve ended before the time limit ({ompl_status})")
    if not setup.haveExactSolutionPath():
        return claim(PlanStatus.APPROXIMATE, _path_array(setup.getSolutionPath(), dof),
                     reason="the path stops short of the goal")
    budget = float(time_limit if simplify_time is None else simplify_time)
    if within_limit:
        budget = min(budget, time_limit - solve_time)
    simplified_s = _simplify(setup, budget) if simplify else 0.0
    bound.deadline = None
    return claim(PlanStatus.SOLVED, _path_array(setup.getSolutionPath(), dof), simplified_s)
