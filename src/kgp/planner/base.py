"""The planner interface, the shared result type, and the registry."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.metrics import ee_path_length, joint_path_length
from kgp.oracle.planners import validate_path

#: Result statuses. Only ``solved`` is a success.
SOLVED, FAILED, TIMEOUT, INVALID, APPROXIMATE = "solved", "failed", "timeout", "invalid", "approximate"


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What any planner returns for one start/goal query.

    Attributes:
        planner: registry name of the planner that produced it.
        status: ``solved``, ``failed``, ``timeout``, ``invalid`` or ``approximate``.
        waypoints: the path [rad], (N, 6); straight joint-space segments between
            waypoints. Empty (0, 6) unless solved.
        planning_time_s: wall-clock time of the query [s], validation excluded.
        ee_path_length_m: flange path length of the densified path [m] (NaN unless solved).
        joint_path_length_rad: joint-space length [rad] (NaN unless solved).
        collision_checks: configurations checked while planning.
        network_calls: batched forward passes of the motion generator.
        repaired: waypoint index ranges ``(i, j)`` of stretches that came from repair.
        reason: why it failed (empty when solved).
        repair_rounds: planning steps of a neural planner whose infeasible prediction went
            through :func:`kgp.planner.repair.repair` (projection, then shortening).
    """

    planner: str
    status: str
    waypoints: np.ndarray
    planning_time_s: float
    ee_path_length_m: float = math.nan
    joint_path_length_rad: float = math.nan
    collision_checks: int = 0
    network_calls: int = 0
    repaired: tuple[tuple[int, int], ...] = ()
    reason: str = ""
    repair_rounds: int = 0

    @property
    def success(self) -> bool:
        return self.status == SOLVED


class Planner(Protocol):
    """Anything that plans a query in a checker's workspace."""

    name: str

    def plan(self, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, time_limit: float = 1.0,
             seed: int | None = None) -> PlanResult:
        """Plan from ``start`` to ``goal`` ((6,) [rad]) within ``time_limit`` [s]."""
        ...


def finish(name: str, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, waypoints: np.ndarray | None,
           started: float, checks_before: int, network_calls: int = 0, repaired=(), status: str = SOLVED,
           reason: str = "", repair_rounds: int = 0) -> PlanResult:
    """Build a result; a path claimed solved is re-validated end to end first.

    The planning time stops before validation: validation is the benchmark's
    guarantee, not the planner's work.
    """
    elapsed = time.perf_counter() - started
    checks = checker.checks - checks_before
    empty = np.zeros((0, 6))
    if status != SOLVED or waypoints is None:
        return PlanResult(name, status, empty, elapsed, collision_checks=checks, network_calls=network_calls, reason=reason,
                          repair_rounds=repair_rounds)
    waypoints = np.asarray(waypoints, dtype=float)
    problem = validate_path(checker, waypoints, start, goal)
    if problem:
        return PlanResult(name, INVALID, empty, elapsed, collision_checks=checks, network_calls=network_calls, reason=problem,
                          repair_rounds=repair_rounds)
    return PlanResult(
        name, SOLVED, waypoints, elapsed,
        ee_path_length_m=ee_path_length(waypoints, checker.workspace.base),
        joint_path_length_rad=joint_path_length(waypoints),
        collision_checks=checks, network_calls=network_calls, repaired=tuple(tuple(r) for r in repaired),
        repair_rounds=repair_rounds,
    )


@dataclass(frozen=True)
class _Entry:
    factory: Callable[..., Planner]
    neural: bool
    help: str = field(default="")


_REGISTRY: dict[str, _Entry] = {}


def register(name: str, neural: bool, help: str = ""):
    def wrap(factory):
        _REGISTRY[name] = _Entry(factory, neural, help)
        return factory

    return wrap


def _load_all() -> None:
    from kgp.planner import kg, ompl_planners  # noqa: F401 - registers planners


def planner_names(neural: bool | None = None) -> list[str]:
    _load_all()
    return [n for n, e in _REGISTRY.items() if neural is None or e.neural == neural]


def is_neural(name: str) -> bool:
    _load_all()
    return name in _REGISTRY and _REGISTRY[name].neural


def make_planner(name: str, model=None, **options) -> Planner:
    """The planner registered as ``name``; neural planners need ``model``."""
    _load_all()
    try:
        entry = _REGISTRY[name]
    except KeyError:
        raise InputError(f"unknown planner {name!r}; allowed: {', '.join(_REGISTRY)}") from None
    if entry.neural:
        if model is None:
            raise InputError(f"planner {name!r} needs a model (--model)")
        return entry.factory(model=model, **options)
    return entry.factory(**options)
