"""Many queries in one call, on all cores: one worker process per core (:mod:`kgp.parallel`), each with its own
checker, network and planner, built once; ``kgp plan --queries FILE.csv`` runs it.

For users who plan thousands of motions (dataset builders, cell schedulers): :func:`plan_many` returns the results
in the order of the queries; :func:`plan_batch` yields them as they finish (what a caller that writes them as they
come, or resumes, wants). Query ``i`` is planned with seed ``seed + i`` whichever worker takes it, so a batch gives
the same paths with any number of workers (for the planners whose paths a seed fixes). Every path is settled
(re-validated end to end) in its worker, as every planner's.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kgp.collision import DEFAULT_RESOLUTION
from kgp.contract.result import PlanResult
from kgp.errors import InputError
from kgp.parallel.checkers import worker_checker
from kgp.parallel.pool import open_workers, run_all
from kgp.world.workspace import Workspace

#: Queries one task carries at most: enough to make the trip to a worker cheap next to planning them, few enough
#: that every worker gets tasks and results stream back.
CHUNK = 32


@dataclass(frozen=True)
class BatchSettings:
    """How every query of a batch is planned.

    Attributes:
        planner: a registered planner's name (``kg-b-fast``: kg-b's loop compiled).
        model: for a neural planner, a checkpoint path or a shipped model's name (None: the default model).
        options: the planner's options (as ``make_planner`` takes them).
        time_limit: per query [s].
        seed: query ``i`` is planned with seed ``seed + i``.
        backend, motion_check, resolution: the checker's (:class:`kgp.collision.CollisionChecker`).
    """

    planner: str = "kg-b-fast"
    model: str | None = None
    options: dict[str, Any] = field(default_factory=dict)
    time_limit: float = 1.0
    seed: int = 0
    backend: str = "fast"
    motion_check: str = "sampled"
    resolution: float = DEFAULT_RESOLUTION

    def __post_init__(self) -> None:
        from kgp.planner.registry import entry  # the registry imports every planner

        entry(self.planner)  # an unknown name: InputError listing the allowed ones
        if not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise InputError(f"the time limit must be a positive number of seconds, got {self.time_limit}")


def plan_many(workspace: Workspace, starts, goals, settings: BatchSettings | None = None, jobs: int = 0) -> list[PlanResult]:
    """Plan ``starts[i] -> goals[i]`` ((N, 6) [rad] each) for every i in ``workspace`` on ``jobs`` worker processes (0:
    one per core, 1: this process); the results in the queries' order."""
    results: list[PlanResult | None] = [None] * len(np.atleast_2d(starts))
    for row, result in plan_batch(workspace, starts, goals, settings, jobs):
        results[row] = result
    return results  # type: ignore[return-value]


def plan_batch(workspace: Workspace, starts, goals, settings: BatchSettings | None = None, jobs: int = 0,
               skip: Iterable[int] = ()) -> Iterator[tuple[int, PlanResult]]:
    """``(i, result)`` for every query ``i`` not in ``skip``, in the order they finish (:func:`plan_many`'s arguments).

    Raises:
        InputError: ``starts`` and ``goals`` are not two (N, 6) arrays of finite numbers.
    """
    settings = settings or BatchSettings()
    starts, goals = _queries(starts, goals)
    skipped = set(int(i) for i in skip)
    todo = [i for i in range(len(starts)) if i not in skipped]
    if not todo:
        return
    workers = open_workers(_setup, (workspace, settings), jobs=jobs, tasks=len(todo))
    try:
        size = max(1, min(CHUNK, math.ceil(len(todo) / (4 * workers.workers))))
        chunks = [[(i, starts[i], goals[i]) for i in todo[k:k + size]] for k in range(0, len(todo), size)]
        for done in run_all(workers, _plan_chunk, chunks):
            yield from done
    finally:
        workers.close()


def _queries(starts, goals) -> tuple[np.ndarray, np.ndarray]:
    starts, goals = (np.atleast_2d(np.asarray(q, dtype=float)) for q in (starts, goals))
    if starts.ndim != 2 or starts.shape[1] != 6 or starts.shape != goals.shape:
        raise InputError(f"starts and goals must both be (N, 6) [rad], got {starts.shape} and {goals.shape}")
    if not (np.isfinite(starts).all() and np.isfinite(goals).all()):
        raise InputError("every start and goal must be finite numbers [rad]")
    return starts, goals


#: This worker process's (checker, planner, settings), set by :func:`_setup`.
_worker: tuple | None = None


def _setup(payload: tuple[Workspace, BatchSettings], pooled: bool) -> None:
    """A worker's checker (kept by :mod:`kgp.parallel.checkers`), network and planner, its kernels loaded."""
    global _worker
    from kgp.planner.models import resolve_model
    from kgp.planner.registry import make_planner, needs_model
    from kgp.planner.warm import warm_up

    workspace, settings = payload
    checker = worker_checker(workspace, settings.resolution, settings.backend, settings.motion_check)
    network = resolve_model(settings.model, workspace.robot) if needs_model(settings.planner) else None
    planner = make_planner(settings.planner, model=network, **settings.options)
    warm_up(checker, network)
    _worker = (checker, planner, settings)


def _plan_chunk(chunk: list[tuple[int, np.ndarray, np.ndarray]]) -> list[tuple[int, PlanResult]]:
    """One task: its queries planned in this worker, each with its own seed."""
    checker, planner, settings = _worker
    return [(i, planner.plan(checker, start, goal, time_limit=settings.time_limit, seed=settings.seed + i))
            for i, start, goal in chunk]
