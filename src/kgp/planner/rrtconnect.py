"""``rrtconnect-fast``: OMPL's RRTConnect compiled, about one kernel call per query.

The search is :func:`kgp.planner.rrtconnect_kernel.rrtconnect` on the fast backend's packed scene (the
checker's own states, motions and resolution, the worker's arm at the view's pose included:
:meth:`kgp.collision.CollisionChecker.kernel_scene`; a motion's answer is the checker's, with stretches
proved free instead of checked state by state, :func:`kgp.planner.rrtconnect_kernel.swept`), seeded, with OMPL's default range
(a fifth of the joint space's diagonal) and brute-force nearest neighbours. numba has no clock, so a
kernel call returns after about :data:`SLICE` checked states and Python looks at the time limit between
calls; a query that needs fewer (most) is one call. The path then goes, like every planner's, through
:func:`kgp.contract.result.settle`, which re-validates it end to end.

The pybullet backend has no kernels: this planner refuses it (InputError: use ``rrtconnect``, OMPL's).
``simplify`` shortens the raw path with kgp's contraction and seeded shortcuts (the rules of
:mod:`kgp.planner.shorten`, compiled: :mod:`kgp.planner.rrtconnect_shorten`), not OMPL's simplifier.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.query import Claim, Query, plan_query
from kgp.contract.result import PlanResult, PlanStatus
from kgp.errors import InputError
from kgp.planner import rrtconnect_bounds as bounds
from kgp.planner import rrtconnect_kernel as kernel
from kgp.planner import rrtconnect_shorten as compiled

#: States one kernel call evaluates before it returns for the clock: ~0.5-1.5 ms of work (a re-plan budget is
#: 16 ms: a slice of 4,096 ran a loaded machine's re-plans 9 ms past it).
SLICE = 1024
#: Rows each tree's array starts with; doubled whenever a tree fills.
ROWS = 128
#: OMPL's default range: this share of the joint space's diagonal (``SelfConfig::configurePlannerRange``).
RANGE_SHARE = 0.2
#: Shortcut attempts of ``simplify`` (between two contractions).
SHORTCUTS = 20


@dataclass(frozen=True)
class Search:
    """What one compiled search found.

    Attributes:
        waypoints: the raw path (N, 6) [rad], exactly from start to goal; None when none was found.
        status: ``solved``, ``timeout`` (the time limit) or ``failed`` (the sample cap).
        reason: why not solved ("" when solved).
        checks: states checked (also added to the checker's ``checks``).
        samples: samples drawn.
    """

    waypoints: np.ndarray | None
    status: PlanStatus
    reason: str
    checks: int
    samples: int


def needs_kernels(checker: CollisionChecker) -> tuple:
    """The checker's packed scene, or InputError for a checker without kernels (the pybullet backend)."""
    scene = checker.kernel_scene()
    if scene is None:
        raise InputError(f"rrtconnect-fast runs on the fast checker's kernels (sampled motion checks); this checker is "
                         f"{checker.backend!r} with {checker.motion_check!r} motions: use rrtconnect (OMPL's) there")
    return scene


def search(checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, time_limit: float, seed: int = 0,
           reach: float | None = None, iterations: int = 0, swept: bool = True, scene: tuple | None = None) -> Search:
    """RRTConnect from ``start`` to ``goal`` ((6,) [rad]) within ``time_limit`` [s] (checked between kernel calls)
    and ``iterations`` samples (0: no cap), steps at most ``reach`` [rad] (None: OMPL's default); ``refused``
    when an end is outside the limits or in collision (:func:`kgp.contract.result.query_problem` says which).
    ``swept``: motions answered by :func:`~kgp.planner.rrtconnect_kernel.swept` (the checker's answers, fewer
    states evaluated; ``checks`` then counts the states evaluated), else state by state in the checker's order.
    ``scene``: the checker's :meth:`~kgp.collision.CollisionChecker.kernel_scene`, when the caller has it."""
    began = time.perf_counter()
    scene = needs_kernels(checker) if scene is None else scene
    lower, upper, extent = _limits(checker)
    reach = RANGE_SHARE * extent if reach is None else float(reach)
    if not (reach > 0 and math.isfinite(reach)):
        raise InputError(f"the range must be a positive number of radians, got {reach}")
    reserve = math.ceil(extent / reach) + 2  # nodes one connection may add, and the sample's
    dof = len(lower)
    nodes, parents = np.empty((2, ROWS, dof)), np.empty((2, ROWS), dtype=np.int64)
    rng, state = np.array([int(seed) % 2**64], dtype=np.uint64), np.zeros(8, dtype=np.int64)
    levers, relative = bounds.levers(checker, scene) if swept else (np.zeros((0, dof)), np.zeros((0, dof)))
    start, goal = np.ascontiguousarray(start, dtype=float), np.ascontiguousarray(goal, dtype=float)
    checks = 0
    try:
        while True:
            counted, path = kernel.rrtconnect(start, goal, nodes, parents, rng, state, lower, upper, reach,
                                              checker.resolution, SLICE, int(iterations), reserve, levers, relative,
                                              *scene)
            checks += counted
            if state[0] == kernel.SOLVED:
                return Search(path, PlanStatus.SOLVED, "", checks, int(state[4]))
            if state[0] == kernel.REFUSED:
                return Search(None, PlanStatus.REFUSED, "an end is outside the limits or in collision", checks, 0)
            if state[0] == kernel.CAPPED:
                return Search(None, PlanStatus.FAILED, f"no path in {iterations} samples", checks, int(state[4]))
            if state[0] == kernel.FULL:
                nodes, parents = _grown(nodes, parents)
            if time.perf_counter() - began >= time_limit:
                return Search(None, PlanStatus.TIMEOUT, "time limit", checks, int(state[4]))
    finally:
        checker.checks += checks


_LIMITS: dict[int, tuple] = {}


def _limits(checker: CollisionChecker) -> tuple[np.ndarray, np.ndarray, float]:
    """The robot's joint limits (lower, upper (dof,) [rad]) and the joint space's diagonal [rad], kept per robot."""
    robot = checker.robot
    kept = _LIMITS.get(id(robot))
    if kept is None or kept[0] is not robot:
        lower, upper = (np.ascontiguousarray(v, dtype=float) for v in (robot.lower, robot.upper))
        kept = _LIMITS[id(robot)] = (robot, lower, upper, float(np.sqrt(np.sum((upper - lower) ** 2))))
    return kept[1], kept[2], kept[3]


def _grown(nodes: np.ndarray, parents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The trees' arrays with twice the rows, the nodes kept."""
    rows = nodes.shape[1]
    bigger = np.empty((2, 2 * rows, nodes.shape[2]))
    bigger[:, :rows] = nodes
    linked = np.full((2, 2 * rows), -1, dtype=np.int64)
    linked[:, :rows] = parents
    return bigger, linked


def shorten(checker: CollisionChecker, path: np.ndarray, seed: int, deadline: float,
            attempts: int = SHORTCUTS) -> np.ndarray:
    """``path`` contracted, shortcut (``attempts`` seeded tries) and contracted again in one kernel call
    (:func:`kgp.planner.rrtconnect_shorten.shorten`, the rules of :mod:`kgp.planner.shorten`); left as it is
    when ``deadline`` (a ``time.perf_counter()`` value) has passed. Its checks are added to the checker's."""
    if time.perf_counter() >= deadline:
        return path
    scene = needs_kernels(checker)
    lower, upper, _ = _limits(checker)
    levers, relative = bounds.levers(checker, scene)
    short, counted = compiled.shorten(np.ascontiguousarray(path, dtype=float), int(attempts), int(seed) % 2**63, lower, upper,
                                      checker.resolution, levers, relative, *scene)
    checker.checks += int(counted)
    return short


@dataclass
class FastRRTConnect:
    """RRTConnect in the compiled layer, behind the planner interface (``kgp plan --planner rrtconnect-fast``).

    Attributes:
        simplify: shorten the path (:func:`shorten`) within what the search left of the time limit.
        reach: the longest step [rad] (None: OMPL's default, a fifth of the joint space's diagonal).
        iterations: the most samples a query draws (0: only the time limit stops it).
        swept: motions answered with proved-free stretches (:func:`~kgp.planner.rrtconnect_kernel.swept`: the
            checker's answers, fewer states evaluated), else every state in the checker's order.
    """

    name: str = "rrtconnect-fast"
    simplify: bool = False
    reach: float | None = None
    iterations: int = 0
    swept: bool = True

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None) -> PlanResult:
        """Plan within ``time_limit`` [s], shortening included, in :func:`kgp.contract.query.plan_query`'s steps;
        the kernel checks both ends first (query_problem's two checks, without two calls from Python)."""
        return plan_query(self.name, checker, start, goal, time_limit, self._solve, seed, ends_checked=False)

    def _solve(self, query: Query) -> Claim:
        checker = query.checker
        scene = needs_kernels(checker)
        seed = 0 if query.seed is None else int(query.seed)
        dof = checker.robot.dof
        if query.start.shape != (dof,) or query.goal.shape != (dof,):
            return Claim(PlanStatus.REFUSED)  # plan_query names the end (query_problem)
        found = search(checker, query.start, query.goal, query.time_limit - query.elapsed(), seed, self.reach,
                       self.iterations, self.swept, scene)
        if found.waypoints is None:  # refused: plan_query names the end and counts query_problem's checks instead
            return Claim(found.status, reason=found.reason)
        if not self.simplify:
            return Claim(waypoints=found.waypoints)
        t0 = time.perf_counter()
        path = shorten(checker, found.waypoints, seed, query.deadline)
        return Claim(waypoints=path, simplification_time_s=time.perf_counter() - t0)


def make_fast_rrtconnect(simplify: bool = False, reach: float | None = None, iterations: int = 0, swept: bool = True,
                         **unknown) -> FastRRTConnect:
    """``rrtconnect-fast`` with its options; InputError for any other option (a typo must not silently do nothing)."""
    if unknown:
        raise InputError(f"planner 'rrtconnect-fast' does not take {', '.join(sorted(unknown))}; "
                         "allowed: iterations, reach, simplify, swept")
    if int(iterations) < 0:
        raise InputError(f"iterations must be >= 0 (0: no cap), got {iterations}")
    return FastRRTConnect(simplify=bool(simplify), reach=None if reach is None else float(reach), iterations=int(iterations),
                          swept=bool(swept))


def make_fast_rrtconnect_simplify(simplify: bool = True, **options) -> FastRRTConnect:
    """``rrtconnect-fast-simplify``: rrtconnect-fast that always shortens its path (the like of
    ``rrtconnect-simplify``, OMPL's RRTConnect and simplifier); InputError for ``simplify=False``."""
    if not simplify:
        raise InputError("planner 'rrtconnect-fast-simplify' always shortens its path; plan with 'rrtconnect-fast' "
                         "for the raw path")
    planner = make_fast_rrtconnect(simplify=True, **options)
    planner.name = "rrtconnect-fast-simplify"
    return planner
