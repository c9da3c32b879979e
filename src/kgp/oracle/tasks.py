"""The oracle's worker side: generate a workspace's problems, plan one problem, and the schedule of both.

Workers are set up once per process with the run's workspaces, settings and
motion (:func:`setup_worker`, through :mod:`kgp.parallel.pool`); a task then carries
only its item: ``(workspace position, problem indices)`` to generate, or a
:class:`~kgp.oracle.problems.OracleProblem` to plan. Checkers come from the worker's cache
(:func:`kgp.parallel.checkers.worker_checker`).
"""

from __future__ import annotations

import collections
import time
from collections.abc import Iterator
from dataclasses import dataclass

from kgp.contract.ompl import plan_ompl
from kgp.oracle.dataset import OracleRecord, OracleSettings
from kgp.oracle.human import OracleMotion
from kgp.oracle.problems import OracleProblem, make_problem, problem_roadmap
from kgp.parallel.payload import Checking, WorkerPayload
from kgp.parallel.pool import Workers, window
from kgp.world.workspace import Workspace


@dataclass(frozen=True)
class Outcome:
    """A finished problem as a worker returns it: the record, its checker work and its wall time [s]."""

    record: OracleRecord
    checks: int
    task_time_s: float


def run_payload(workspaces: dict[str, Workspace], settings: OracleSettings, motion: OracleMotion | None) -> WorkerPayload:
    """The oracle run's :class:`~kgp.parallel.payload.WorkerPayload`: its workspaces in run order, settings, arm motion."""
    return WorkerPayload(dict(workspaces), settings, Checking(settings.resolution_rad, settings.backend, settings.motion_check),
                         motion=motion)


_run: WorkerPayload | None = None


def setup_worker(payload: WorkerPayload, pooled: bool) -> None:
    """Hold the run's payload in this worker process (:data:`kgp.parallel.pool.Setup`)."""
    global _run
    _run = payload


def _payload() -> WorkerPayload:
    if _run is None:
        raise RuntimeError("an oracle task ran in a process that setup_worker did not prepare")
    return _run


def generate_problems(item: tuple[int, tuple[int, ...]]) -> list[OracleProblem]:
    """Worker task: the problems ``indices`` of workspace number ``workspace_index``.

    Each workspace's roadmap is built once here, not once per problem.
    """
    workspace_index, indices = item
    run = _payload()
    settings = run.settings
    checker = run.checker(list(run.workspaces)[workspace_index], motion_check="sampled")  # problems alike either way
    roadmap = problem_roadmap(checker, settings.seed)
    motion = None if run.motion is None else run.motion.motion
    return [make_problem(checker, settings.seed, workspace_index, i, settings.allow_trivial, roadmap, motion, settings.queries)
            for i in indices]


def solve_problem(problem: OracleProblem) -> Outcome:
    """Worker task: plan ``problem`` with the run's oracle settings."""
    run = _payload()
    settings = run.settings
    t0 = time.perf_counter()
    checker = run.checker(problem.workspace)
    if checker.workspace.human is not None:
        checker = checker.with_human(problem.human)  # None: a static problem in a workspace with an arm
    checks_before = checker.checks
    result = plan_ompl(checker, problem.start, problem.goal, settings.planner, settings.time_limit_s, simplify=settings.simplify,
                       converge=settings.convergence)
    record = OracleRecord(
        workspace=problem.workspace,
        index=problem.index,
        seed=problem.seed,
        start=problem.start,
        goal=problem.goal,
        split=problem.split,
        status=result.status.value,
        planning_time_s=result.planning_time_s,
        cost_ee_m=result.ee_path_length_m,  # the file's key names (docs/formats.md, "Oracle dataset")
        cost_joint_rad=result.joint_path_length_rad,
        waypoints=result.waypoints,  # (0, 6) unless solved
        human=problem.human,
        human_time_s=problem.human_time_s,
    )
    return Outcome(record, checker.checks - checks_before, time.perf_counter() - t0)


def schedule(workers: Workers, pending: dict[int, list[int]]) -> Iterator[Outcome]:
    """Run the pending problems (workspace position -> indices) on ``workers``; yield each outcome as it arrives.

    One workspace's problems are generated (roadmap and all) while the other
    workers plan the previous workspace's problems, so the roadmaps cost one
    worker's time, not everyone's. At most :func:`kgp.parallel.pool.window` tasks are in flight.
    """
    generate = [(w, tuple(indices)) for w, indices in pending.items()]
    generate.reverse()
    problems: collections.deque[OracleProblem] = collections.deque()
    limit = window(workers)
    in_flight = generating = 0
    while generate or problems or in_flight:
        while in_flight < limit:
            if generate and not generating and len(problems) < limit:
                workers.submit(generate_problems, generate.pop(), "generate")
                generating = 1
            elif problems:
                workers.submit(solve_problem, problems.popleft(), "solve")
            else:
                break
            in_flight += 1
        tag, result = workers.next()
        in_flight -= 1
        if tag == "generate":
            generating = 0
            problems.extend(sorted(result, key=lambda p: p.index))
        else:
            yield result
