"""KG-Planner A and B (paper section IV-D, Algorithm 1) and named improvements.

- ``kg-a``: single-directional. From the start, predict the next configuration
  toward the goal, accept it if it and the motion to it are collision-free,
  then try the straight motion to the goal; fail on the first infeasible
  prediction or when the step budget is spent.
- ``kg-b``: bi-directional, Algorithm 1 as written. First the straight
  start-goal motion; then each iteration predicts both frontiers' next
  configurations in one batched network call, requires both to be feasible
  (state and motion from the previous frontier), and checks the "virtual
  interpolation" between the two new frontiers; on success the branches are
  stitched. An infeasible prediction ends the query as a failure, as in the
  paper's algorithm (``return {}``).
- ``kg-b-lsc``: ``kg-b`` followed by lazy states contraction (MPNet): drop
  every waypoint whose neighbours connect directly.
- ``kg-hybrid``: bi-directional expansion that keeps a branch's feasible
  prediction even when the other branch's is not; if the branches have not
  met, the gap between the frontiers is repaired by a second neural attempt
  (the other targeting mode) and then by OMPL's RRTConnect for that stretch
  only; then lazy states contraction.

Targets: each branch aims at the fixed goal/start (``fixed``, the default) or
at the other branch's frontier (``frontier``, as in MPNet). With the shipped
clearance-trained model ``fixed`` solves more (55.1% vs 51.5% of the 960 test
problems, kg-hybrid 100% either way); with the earlier imitation-only model
``frontier`` did (18.1% vs 16.0%). See docs/results.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.planner.base import FAILED, SOLVED, TIMEOUT, PlanResult, finish, register

TARGET_MODES = ("frontier", "fixed")
#: Time [s] OMPL may spend shortening kg-hybrid's RRTConnect repair (at most a quarter of what is left).
REPAIR_SIMPLIFY_S = 0.02


@dataclass(frozen=True)
class KGOptions:
    """Knobs of the neural planners.

    Attributes:
        max_steps: the step budget delta: network iterations per query.
        targets: ``frontier`` or ``fixed`` (see the module docstring).
    """

    max_steps: int = 50
    targets: str = "fixed"

    def __post_init__(self) -> None:
        if self.max_steps < 1:
            raise InputError(f"max_steps must be >= 1, got {self.max_steps}")
        if self.targets not in TARGET_MODES:
            raise InputError(f"targets must be one of {', '.join(TARGET_MODES)}, got {self.targets!r}")


def _feasible(checker: CollisionChecker, current: np.ndarray, proposal: np.ndarray) -> bool:
    return checker.is_valid(proposal) and checker.is_motion_valid(current, proposal)


def contract(checker: CollisionChecker, path: np.ndarray, deadline: float | None = None) -> np.ndarray:
    """Lazy states contraction: from each kept waypoint jump to the farthest one it sees directly.

    Args:
        path: a valid path (N, 6).
        deadline: a ``time.perf_counter()`` value; past it the rest of the path is
            kept as it is (still valid, only less short).

    Returns:
        A valid sub-sequence of ``path`` (M, 6), M <= N, with the same ends.
    """
    path = np.asarray(path, dtype=float)
    if len(path) <= 2:
        return path
    kept = [0]
    i = 0
    last = len(path) - 1
    while i < last:
        if deadline is not None and time.perf_counter() > deadline:
            kept.extend(range(i + 1, last + 1))
            break
        j = last
        while j > i + 1 and not checker.is_motion_valid(path[i], path[j]):
            j -= 1
        kept.append(j)
        i = j
    return path[kept]


class _Neural:
    name = "kg"

    def __init__(self, model, options: KGOptions | None = None, **overrides) -> None:
        self.model = model
        base = options or KGOptions()
        self.options = KGOptions(**{**base.__dict__, **overrides}) if overrides else base
        self._corner_cache: tuple | None = None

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
        return np.asarray(self.model.predict(current, target, corners), dtype=float)


class KGPlannerA(_Neural):
    name = "kg-a"

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None) -> PlanResult:
        started, checks = time.perf_counter(), checker.checks
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if checker.is_motion_valid(start, goal):
            return finish(self.name, checker, start, goal, np.stack([start, goal]), started, checks)
        path, calls = [start], 0
        for _ in range(self.options.max_steps):
            if time.perf_counter() - started > time_limit:
                return finish(self.name, checker, start, goal, None, started, checks, calls, status=TIMEOUT, reason="time limit")
            proposal = self._predict(checker, path[-1][None], goal[None])[0]
            calls += 1
            if not _feasible(checker, path[-1], proposal):
                return finish(self.name, checker, start, goal, None, started, checks, calls, status=FAILED,
                              reason=f"infeasible prediction at step {calls}")
            path.append(proposal)
            if checker.is_motion_valid(proposal, goal):
                path.append(goal)
                return finish(self.name, checker, start, goal, np.stack(path), started, checks, calls)
        return finish(self.name, checker, start, goal, None, started, checks, calls, status=FAILED, reason="step budget spent")


def _bidirectional(planner: _Neural, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, started: float,
                   time_limit: float, targets: str, strict: bool, max_steps: int):
    """Grow both branches; returns (forward, backward, connected, calls, reason)."""
    forward, backward, calls = [start], [goal], 0
    for _ in range(max_steps):
        if time.perf_counter() - started > time_limit:
            return forward, backward, False, calls, "time limit"
        qa, qb = forward[-1], backward[-1]
        aims = np.stack([qb, qa]) if targets == "frontier" else np.stack([goal, start])
        proposal = planner._predict(checker, np.stack([qa, qb]), aims)
        calls += 1
        ok_a = _feasible(checker, qa, proposal[0])
        ok_b = (ok_a or not strict) and _feasible(checker, qb, proposal[1])
        if strict and not (ok_a and ok_b):
            return forward, backward, False, calls, f"infeasible prediction at step {calls}"
        if not (ok_a or ok_b):
            return forward, backward, False, calls, f"both branches stalled at step {calls}"
        if ok_a:
            forward.append(proposal[0])
        if ok_b:
            backward.append(proposal[1])
        if checker.is_motion_valid(forward[-1], backward[-1]):
            return forward, backward, True, calls, ""
    return forward, backward, False, calls, "step budget spent"


class KGPlannerB(_Neural):
    name = "kg-b"
    shortcut = False

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None) -> PlanResult:
        started, checks = time.perf_counter(), checker.checks
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if checker.is_motion_valid(start, goal):
            return finish(self.name, checker, start, goal, np.stack([start, goal]), started, checks)
        forward, backward, connected, calls, reason = _bidirectional(
            self, checker, start, goal, started, time_limit, self.options.targets, strict=True, max_steps=self.options.max_steps
        )
        if not connected:
            status = TIMEOUT if reason == "time limit" else FAILED
            return finish(self.name, checker, start, goal, None, started, checks, calls, status=status, reason=reason)
        path = np.stack(forward + backward[::-1])
        if self.shortcut:
            path = contract(checker, path)
        return finish(self.name, checker, start, goal, path, started, checks, calls)


class KGPlannerBContracted(KGPlannerB):
    name = "kg-b-lsc"
    shortcut = True


class KGHybrid(_Neural):
    """Neural planning with a repair of the gap: neural first, RRTConnect for that stretch last."""

    name = "kg-hybrid"

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None) -> PlanResult:
        from kgp.oracle.planners import plan_ompl

        started, checks = time.perf_counter(), checker.checks
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if checker.is_motion_valid(start, goal):
            return finish(self.name, checker, start, goal, np.stack([start, goal]), started, checks)
        steps = self.options.max_steps
        forward, backward, connected, calls, reason = _bidirectional(
            self, checker, start, goal, started, time_limit, self.options.targets, strict=False, max_steps=steps
        )
        middle: list[np.ndarray] = []
        if not connected and time.perf_counter() - started < time_limit:
            other = "fixed" if self.options.targets == "frontier" else "frontier"
            a, b, connected, more, reason = _bidirectional(
                self, checker, forward[-1], backward[-1], started, time_limit, other, strict=False, max_steps=steps
            )
            calls += more
            if connected:
                middle = a[1:] + b[::-1][:-1]
            else:
                forward, backward = forward + a[1:], backward + b[1:]
        repaired_from = None
        if not connected:
            remaining = time_limit - (time.perf_counter() - started)
            if remaining <= 0:
                return finish(self.name, checker, start, goal, None, started, checks, calls, status=TIMEOUT, reason="time limit")
            # RRTConnect's raw path zigzags: OMPL's simplification shortens the
            # stretch, with a budget that keeps the query inside its time limit
            raw = plan_ompl(checker, forward[-1], backward[-1], planner="rrtconnect", time_limit=remaining,
                            simplify=True, simplify_time=min(REPAIR_SIMPLIFY_S, 0.25 * remaining), within_limit=True,
                            validate=False)  # finish() validates the stitched path end to end
            if not raw.success:
                return finish(self.name, checker, start, goal, None, started, checks, calls, status=FAILED,
                              reason=f"repair failed: {raw.reason or raw.status}")
            middle = list(raw.waypoints[1:-1])
            repaired_from = len(forward) - 1
        path = np.stack(forward + middle + backward[::-1])
        flags = np.zeros(len(path), dtype=bool)
        if repaired_from is not None:
            flags[repaired_from + 1: repaired_from + 1 + len(middle)] = True
        contracted = contract(checker, path, deadline=started + time_limit)
        repaired = _repaired_ranges(path, flags, contracted)
        return finish(self.name, checker, start, goal, contracted, started, checks, calls, repaired=repaired,
                      status=SOLVED)


def _repaired_ranges(path: np.ndarray, flags: np.ndarray, contracted: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges in ``contracted`` of segments touching a repaired waypoint of ``path``."""
    if not flags.any():
        return []
    # contracted is a sub-sequence of path: map each kept waypoint to its index in path
    index, kept = 0, []
    for q in contracted:
        while not np.array_equal(path[index], q):
            index += 1
        kept.append(index)
    marked = [i for i, k in enumerate(kept) if flags[k]]
    if not marked:
        return []
    return [(max(0, marked[0] - 1), min(len(kept) - 1, marked[-1] + 1))]


def _register(name: str, cls, help: str) -> None:
    def make(model, options: KGOptions | None = None, **overrides):
        return cls(model, options, **overrides)

    register(name, neural=True, help=help)(make)


_register("kg-a", KGPlannerA, "KG-Planner A (single-directional, the paper)")
_register("kg-b", KGPlannerB, "KG-Planner B (bi-directional, Algorithm 1)")
_register("kg-b-lsc", KGPlannerBContracted, "KG-Planner B + lazy states contraction")
_register("kg-hybrid", KGHybrid, "KG-Planner B with neural + RRTConnect repair and contraction")
