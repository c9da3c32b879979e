"""``rrtconnect-fast``: OMPL's RRTConnect compiled, about one kernel call per query.

The search is :func:`kgp.planner.rrtconnect_kernel.rrtconnect` on the fast backend's packed scene (the
checker's own states, motions and resolution, the worker's arm at the view's pose included:
:meth:`kgp.collision.CollisionChecker.kernel_scene`; a motion's answer is the checker's, with stretches
proved free instead of checked state by state, :func:`kgp.planner.rrtconnect_kernel.swept`), seeded, with OMPL's default range
(a fifth of the joint space's diagonal) and brute-force nearest neighbours. numba has no clock, so a
kernel call returns after about :data:`SLICE` checked states and Python looks at the time limit between
calls; a query that needs fewer (most) is one call. The path then goes, like every planner's, through
:func:`kgp.planning.result.settle`, which re-validates it end to end.

The pybullet backend has no kernels: this planner refuses it (InputError: use ``rrtconnect``, OMPL's).
``simplify`` shortens the raw path with kgp's contraction and seeded shortcuts
(:mod:`kgp.planner.shorten`), not OMPL's simplifier.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.geometry.kernels import BALL
from kgp.planner import rrtconnect_kernel as kernel
from kgp.planner.shorten import contract, shortcut
from kgp.planning.result import PlanResult, PlanStatus, query_problem, settle

#: States one kernel call checks before it returns for the clock: ~1-3 ms of checks.
SLICE = 4096
#: Rows each tree's array starts with; doubled whenever a tree fills.
ROWS = 512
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
           reach: float | None = None, iterations: int = 0, swept: bool = True) -> Search:
    """RRTConnect from ``start`` to ``goal`` ((6,) [rad], both valid) within ``time_limit`` [s] (checked between
    kernel calls) and ``iterations`` samples (0: no cap), steps at most ``reach`` [rad] (None: OMPL's default).
    ``swept``: motions answered by :func:`~kgp.planner.rrtconnect_kernel.swept` (the checker's answers, fewer
    states evaluated; ``checks`` then counts the states evaluated), else state by state in the checker's order."""
    began = time.perf_counter()
    scene = needs_kernels(checker)
    lower, upper = (np.ascontiguousarray(v, dtype=float) for v in (checker.robot.lower, checker.robot.upper))
    extent = float(np.sqrt(np.sum((upper - lower) ** 2)))
    reach = RANGE_SHARE * extent if reach is None else float(reach)
    if not (reach > 0 and math.isfinite(reach)):
        raise InputError(f"the range must be a positive number of radians, got {reach}")
    reserve = math.ceil(extent / reach) + 2  # nodes one connection may add, and the sample's
    nodes = np.empty((2, ROWS, len(lower)))
    nodes[0, 0], nodes[1, 0] = start, goal
    parents = np.full((2, ROWS), -1, dtype=np.int64)
    sizes = np.ones(2, dtype=np.int64)
    rng = np.array([int(seed) % 2**64], dtype=np.uint64)
    state = np.zeros(5, dtype=np.int64)
    levers, relative = _levers(checker, scene) if swept else (np.zeros((0, len(lower))), np.zeros((0, len(lower))))
    checks = 0
    try:
        while True:
            checks += int(kernel.rrtconnect(nodes, parents, sizes, rng, state, lower, upper, reach, checker.resolution,
                                            SLICE, int(iterations), reserve, levers, relative, *scene))
            if state[0] == kernel.SOLVED:
                break
            if state[0] == kernel.CAPPED:
                return Search(None, PlanStatus.FAILED, f"no path in {iterations} samples", checks, int(state[4]))
            if state[0] == kernel.FULL:
                nodes, parents = _grown(nodes, parents)
            if time.perf_counter() - began >= time_limit:
                return Search(None, PlanStatus.TIMEOUT, "time limit", checks, int(state[4]))
    finally:
        checker.checks += checks
    return Search(_path(nodes, parents, int(state[2]), int(state[3])), PlanStatus.SOLVED, "", checks, int(state[4]))


_LEVERS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def segment_levers(scene: tuple, dof: int) -> np.ndarray:
    """How far [m] any point of each capsule's *segment* can move per unit of each joint value, (C, dof), from a
    Scene's packed chain (``scene[0]``, ``scene[1]``) and capsules (``scene[3]``, ``scene[4]``).

    :meth:`kgp.geometry.scene.Scene._levers`'s bound without the radius (a capsule is its segment grown by
    the radius, which no motion changes), and for the joint that turns the capsule's own link the ends'
    distance from its axis (the wrist's capsules lie along their joints' axes and hardly move when they turn).
    Up the chain: the ends' distance from the link origin plus every joint offset on the way."""
    chain_int, chain, capsules, capsule_link = scene[0], scene[1], scene[3], scene[4]
    joint_of_child = {int(chain_int[k, 1]): k for k in range(len(chain_int))}
    levers = np.zeros((len(capsules), dof))
    for c in range(len(capsules)):
        ends = capsules[c, 0:6].reshape(2, 3)
        link, reach, own = int(capsule_link[c]), float(np.max(np.linalg.norm(ends, axis=1))), True
        while link in joint_of_child:
            k = joint_of_child[link]
            kind, index = int(chain_int[k, 2]), int(chain_int[k, 3])
            if index >= 0:
                axis = chain[k, 12:15] / np.linalg.norm(chain[k, 12:15])
                across = float(np.max(np.linalg.norm(ends - np.outer(ends @ axis, axis), axis=1)))
                levers[c, index] = 1.0 if kind == 2 else (across if own else reach)
            own = False  # the ends are in the own joint's frame only (a fixed joint first: the chain bound after it)
            reach += float(np.linalg.norm(chain[k, 9:12]))
            link = int(chain_int[k, 0])
    return levers


def _levers(checker: CollisionChecker, scene: tuple) -> tuple[np.ndarray, np.ndarray]:
    """The capsules' segment levers (C, dof) [m/rad] (:func:`segment_levers`), then (P + Q, dof): each self pair's
    (the lever of the capsule a joint moves where it moves one capsule of the pair and not the other, 0 where it
    moves both or neither: the pair's distance does not change then) and each round-shape pair's (its capsule's,
    0 for a first joint that turns about the shape, :func:`_axial_shapes`). Kept per backend scene (built once)."""
    key = checker.kernel_levers()  # the scene's own table: one object per backend
    kept = _LEVERS.get(id(key))
    if kept is None or kept[0] is not key:
        levers = segment_levers(scene, checker.robot.dof)
        pairs = scene[6]
        moves = key > 0  # which joints move which capsule (the chain's table; a segment on its axis has lever 0)
        first, second = pairs[:, 0], pairs[:, 1]
        relative = np.where(moves[first] & ~moves[second], levers[first], 0.0) + np.where(
            moves[second] & ~moves[first], levers[second], 0.0)
        turning = levers[scene[8][:, 1]].copy()
        axial = _axial_shapes(scene)
        turning[axial[scene[8][:, 0]], 0] = 0.0
        kept = _LEVERS[id(key)] = (key, np.ascontiguousarray(levers), np.ascontiguousarray(np.vstack([relative, turning])))
    return kept[1], kept[2]


def _axial_shapes(scene: tuple) -> np.ndarray:
    """Which round shapes (``scene[7]``) turning the first joint leaves where they are relative to the arm: a
    cylinder on the joint's axis (the base housing), a ball centred on it; (Y,) bool. The first joint's axis
    is fixed in the world (its parent is the root), so such a shape's distance to any capsule ignores it."""
    chain_int, chain, base, shapes = scene[0], scene[1], scene[2], scene[7]
    if not len(chain_int) or chain_int[0, 0] != 0 or chain_int[0, 2] != 1 or chain_int[0, 3] != 0:
        return np.zeros(len(shapes), dtype=bool)
    turn, origin = base[:9].reshape(3, 3), chain[0, :9].reshape(3, 3)
    axis = turn @ origin @ chain[0, 12:15]
    axis /= np.linalg.norm(axis)
    point = base[9:12] + turn @ chain[0, 9:12]
    offset = shapes[:, 0:3] - point
    off_axis = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)
    along = np.linalg.norm(np.cross(shapes[:, 3:6], axis), axis=1)
    return (off_axis < 1e-12) & ((shapes[:, 15] == BALL) | (along < 1e-12))


def _grown(nodes: np.ndarray, parents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The trees' arrays with twice the rows, the nodes kept."""
    rows = nodes.shape[1]
    bigger = np.empty((2, 2 * rows, nodes.shape[2]))
    bigger[:, :rows] = nodes
    linked = np.full((2, 2 * rows), -1, dtype=np.int64)
    linked[:, :rows] = parents
    return bigger, linked


def _path(nodes: np.ndarray, parents: np.ndarray, start_node: int, goal_node: int) -> np.ndarray:
    """Start root .. ``start_node`` of the start tree, then ``goal_node`` .. goal root of the goal tree."""
    forward, backward = [], []
    node = start_node
    while node >= 0:
        forward.append(node)
        node = parents[0, node]
    node = goal_node
    while node >= 0:
        backward.append(node)
        node = parents[1, node]
    return np.concatenate([nodes[0, forward[::-1]], nodes[1, backward]])


def shorten(checker: CollisionChecker, path: np.ndarray, seed: int, deadline: float) -> np.ndarray:
    """``path`` contracted, shortcut (:data:`SHORTCUTS` seeded attempts) and contracted again, up to ``deadline``."""
    path = contract(checker, path, deadline=deadline)
    path = shortcut(checker, path, SHORTCUTS, seed=seed, deadline=deadline)
    return contract(checker, path, deadline=deadline)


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
        """Plan within ``time_limit`` [s], shortening included; refused endpoints as every planner refuses them."""
        if not (time_limit > 0 and math.isfinite(time_limit)):
            raise InputError(f"time limit must be a positive number of seconds, got {time_limit}")
        started, before = time.perf_counter(), checker.checks
        needs_kernels(checker)
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        seed = 0 if seed is None else int(seed)

        def result(path, status=PlanStatus.SOLVED, reason="", simplified=0.0) -> PlanResult:
            return settle(self.name, checker, start, goal, path, status=status, reason=reason,
                          planning_time_s=time.perf_counter() - started, simplification_time_s=simplified,
                          collision_checks=checker.checks - before)

        refusal = query_problem(checker, start, goal)
        if refusal:
            return result(None, PlanStatus.REFUSED, refusal)
        found = search(checker, start, goal, time_limit - (time.perf_counter() - started), seed, self.reach, self.iterations,
                       self.swept)
        if found.waypoints is None:
            return result(None, found.status, found.reason)
        if not self.simplify:
            return result(found.waypoints)
        t0 = time.perf_counter()
        path = shorten(checker, found.waypoints, seed, started + time_limit)
        return result(path, simplified=time.perf_counter() - t0)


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
