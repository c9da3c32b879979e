"""Running the benchmark: problems out to workers, rows back to one writer, resumable.

The unit of work is one problem: a worker runs every row on it in order
(neural rows first, so KG-Planner B's cost is known before the margin rows
need it) with one collision checker per workspace, and returns the rows. The
main process is the only writer: it appends each finished problem to
``<out>/runs.jsonl`` (flushed), so a rerun of the same command skips the
problems already there and plans only the rest. Workers, their checkers and the
journal are the oracle's too (:mod:`kgp.parallel`).

Warm timing: each worker loads the model, imports OMPL, and runs one network
call before its first problem; checkers are built outside the timed calls.
OMPL's random generator accepts a seed only before its first use, so it is
seeded once per worker process with the run seed; the neural planners and the
problems take theirs from the run seed and the problem.
"""

from __future__ import annotations

import logging
import math
import os
import time
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kgp.bench.problems import BenchProblem, ProblemSet
from kgp.bench.protocol import Row, run_row
from kgp.collision import CollisionChecker
from kgp.contract.ompl import plan_ompl, seed_ompl
from kgp.errors import FormatError, InputError, SettingsMismatchError
from kgp.files.formats import BENCH_JOURNAL_FORMAT
from kgp.files.json_values import json_number
from kgp.parallel.journal import JournalWriter, read_lines
from kgp.parallel.payload import Checking, WorkerPayload
from kgp.parallel.pool import open_workers, run_all
from kgp.world.workspace import Workspace

log = logging.getLogger(__name__)

JOURNAL_NAME = "runs.jsonl"
#: Reference sources, in the order they are tried.
REFERENCE_KG_B, REFERENCE_ORACLE, REFERENCE_LONG_RRTSTAR, REFERENCE_NONE = "kg-b", "oracle", "rrtstar-long", "none"


@dataclass(frozen=True)
class BenchSettings:
    """Everything that decides what a benchmark computes; a run is resumed only with equal settings.

    Attributes:
        rows: row labels (``kg-b``, ``rrt``, ``rrtstar@10%`` ...), in run order.
        max_time_s: time limit of every row on every problem [s].
        seed: seeds OMPL (per worker) and the neural planners.
        resolution_rad: motion-check resolution of every planner and of validation [rad].
        reference_time_s: RRT* time [s] for the reference where neither kg-b nor the oracle has a cost.
        source: where the problems came from.
        model: the model's path (or a stand-in's name), recorded for provenance.
        backend: the collision checker backend of every planner and of validation (``fast`` or
            ``pybullet``); a journal written before the rename has it as ``checker``, one without
            either was written before there was a choice, with pybullet.
        motion_check: ``sampled`` or ``certified`` motion checks; a journal without it was sampled.
    """

    rows: tuple[str, ...]
    max_time_s: float = 8.0
    seed: int = 0
    resolution_rad: float = 0.01
    reference_time_s: float = 8.0
    source: str = ""
    model: str = ""
    backend: str = "fast"
    motion_check: str = "sampled"

    def __post_init__(self) -> None:
        object.__setattr__(self, "rows", tuple(self.rows))
        for name in ("max_time_s", "reference_time_s", "resolution_rad"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise InputError(f"{name} must be a positive number, got {value}")

    @property
    def parsed_rows(self) -> list[Row]:
        return [Row.parse(label) for label in self.rows]

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["rows"] = list(self.rows)
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> BenchSettings:
        values = {k: (tuple(v) if k == "rows" else v) for k, v in data.items()}
        old = values.pop("checker", "pybullet")  # the old name; absent: written before the fast backend existed
        values.setdefault("backend", old)
        values.setdefault("motion_check", "sampled")  # written before certified motion checks existed
        return cls(**values)

    def check_same(self, other: BenchSettings, source: str) -> None:
        diffs = [f"{k} {v!r} there, {getattr(other, k)!r} now" for k, v in self.to_json().items()
                 if (list(getattr(other, k)) if k == "rows" else getattr(other, k)) != v]
        if diffs:
            raise SettingsMismatchError(f"{source} was made with other settings ({'; '.join(diffs)}); "
                                        "rerun with those settings to resume, or choose another --out")


@dataclass(frozen=True)
class ProblemOutcome:
    """A finished problem: one dict per row (keys: :data:`kgp.files.formats.BENCH_RUN_COLUMNS`), and its wall time [s]."""

    workspace: str
    problem: int
    rows: list[dict[str, Any]]
    task_time_s: float = 0.0


# -- one problem ----------------------------------------------------------------------
def _record(row: Row, problem: BenchProblem, attempt, reference: float, source: str) -> dict[str, Any]:
    return {
        "planner": row.label,
        "base_planner": row.planner,
        "margin": row.margin,
        "workspace": problem.workspace,
        "problem": problem.index,
        "success": attempt.success,
        "status": attempt.status,
        "planning_time_s": attempt.result.planning_time_s,
        "ee_path_length_m": json_number(attempt.result.ee_path_length_m),
        "joint_path_length_rad": json_number(attempt.result.joint_path_length_rad),
        "collision_checks": attempt.result.collision_checks,
        "network_calls": attempt.result.network_calls,
        "attempts": attempt.attempts,
        "waypoints": len(attempt.result.waypoints),
        "reference_cost_m": json_number(reference) if row.margin is not None else None,
        "reference_source": source if row.margin is not None else "",
        "target_cost_m": json_number(attempt.target_cost_m),
        "reason": attempt.reason,
    }


def bench_problem(problem: BenchProblem, checker: CollisionChecker, settings: BenchSettings, model=None) -> ProblemOutcome:
    """Run every row of ``settings`` on ``problem`` (neural rows first) and record them."""
    t0 = time.perf_counter()
    rows = settings.parsed_rows
    seed = int(np.random.SeedSequence([settings.seed, problem.index, zlib.crc32(problem.workspace.encode())]).generate_state(1)[0])
    done: dict[str, Any] = {}
    for row in (r for r in rows if r.needs_model):
        done[row.label] = run_row(row, checker, problem.start, problem.goal, settings.max_time_s, model=model, seed=seed)
    reference, source = math.nan, REFERENCE_NONE
    if any(r.margin is not None for r in rows):
        kg_b = done.get("kg-b")
        if kg_b is None and model is not None:  # not a row, but the margin rule needs its cost
            kg_b = run_row(Row("kg-b"), checker, problem.start, problem.goal, settings.max_time_s, model=model, seed=seed)
        if kg_b is not None and kg_b.success:
            reference, source = kg_b.result.ee_path_length_m, REFERENCE_KG_B
        elif math.isfinite(problem.oracle_cost_m):
            reference, source = problem.oracle_cost_m, REFERENCE_ORACLE
        else:
            long_run = plan_ompl(checker, problem.start, problem.goal, "rrtstar", settings.reference_time_s, simplify=True)
            if long_run.success:
                reference, source = long_run.ee_path_length_m, REFERENCE_LONG_RRTSTAR
    for row in (r for r in rows if not r.needs_model):
        done[row.label] = run_row(row, checker, problem.start, problem.goal, settings.max_time_s, reference_cost=reference)
    records = [_record(row, problem, done[row.label], reference, source) for row in rows]
    return ProblemOutcome(problem.workspace, problem.index, records, time.perf_counter() - t0)


# -- the worker side ----------------------------------------------------------------------
def run_payload(workspaces: dict[str, Workspace], settings: BenchSettings, model_source) -> WorkerPayload:
    """The benchmark's :class:`~kgp.parallel.payload.WorkerPayload`: the workspaces by name, the settings, the
    model (a checkpoint path or the network itself)."""
    return WorkerPayload(dict(workspaces), settings, Checking(settings.resolution_rad, settings.backend, settings.motion_check),
                         model=model_source)


_state: dict[str, Any] = {"models": {}}


def _model(source, robot: str):
    """A model from a checkpoint path (loaded once per process, for the workspaces' robot) or the object itself."""
    if source is None or hasattr(source, "predict"):
        return source
    models = _state["models"]
    if (source, robot) not in models:
        from kgp.planner.models import resolve_model

        models[(source, robot)] = resolve_model(Path(source), robot)
    return models[(source, robot)]


def _warm_up(model, payload: WorkerPayload) -> None:
    """Every kernel, the network and OMPL loaded before the first timed query (:func:`kgp.planner.warm.warm_up`)."""
    from kgp.planner.warm import warm_up

    warm_up(payload.checker(next(iter(payload.workspaces))), model)


def setup_worker(payload: WorkerPayload, pooled: bool) -> None:
    """Load the model, seed OMPL and warm both up in this worker process (:data:`kgp.parallel.pool.Setup`)."""
    if pooled:
        import torch

        torch.set_num_threads(1)  # one core per worker: torch's own threads would fight the other workers
    _state["run"] = payload
    _state["model"] = _model(payload.model, payload.robot)  # kgp bench checked the model was trained for it
    seed_ompl(payload.settings.seed)
    _warm_up(_state["model"], payload)


def _solve(problem: BenchProblem) -> ProblemOutcome:
    """Worker task: every row of the run on ``problem``."""
    run: WorkerPayload = _state["run"]
    return bench_problem(problem, run.checker(problem.workspace), run.settings, _state["model"])


# -- the journal ---------------------------------------------------------------------------
def _outcome(data: dict[str, Any]) -> ProblemOutcome:
    return ProblemOutcome(data["workspace"], int(data["problem"]), data["rows"], data.get("task_time_s", 0.0))


def read_journal(path: Path) -> tuple[BenchSettings | None, list[ProblemOutcome]]:
    """Settings and finished problems of ``<out>/runs.jsonl``; a torn last line is ignored."""
    header, outcomes = read_lines(path, BENCH_JOURNAL_FORMAT, _outcome, "delete it to re-run that problem")
    if header is None:
        return None, []
    if not isinstance(header.get("settings"), dict):
        raise FormatError(f"{path}: the header holds no settings; delete the journal to start over")
    return BenchSettings.from_json(header["settings"]), outcomes


@dataclass(frozen=True)
class BenchRun:
    """What a benchmark run holds after it finished.

    Attributes:
        settings: the run's settings.
        outcomes: every finished problem (this run's and resumed ones), in problem order.
        planned: problems run by this call (the rest were resumed).
        wall_s: wall time of this call's planning [s].
        workers: processes (or Ray CPUs) that ran problems.
    """

    settings: BenchSettings
    outcomes: list[ProblemOutcome]
    planned: int
    wall_s: float
    workers: int
    workspaces: dict[str, Workspace] = field(default_factory=dict)

    @property
    def records(self) -> list[dict[str, Any]]:
        return [row for outcome in self.outcomes for row in outcome.rows]


def run_bench(
    out: str | os.PathLike,
    problems: ProblemSet,
    settings: BenchSettings,
    model_source=None,
    jobs: int = 0,
    ray_address: str | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[ProblemOutcome], None] | None = None,
) -> BenchRun:
    """Run every row on every problem into ``out`` (a folder), resuming what ``out/runs.jsonl`` holds.

    Args:
        model_source: a checkpoint path (each worker loads it) or a model object with ``predict``.
        jobs: local worker processes; 0 means all cores. Ignored with ``ray_address``.
        on_start: called with (problems already done, problems in the run).
        on_result: called in the writer with every finished problem.

    Raises:
        SettingsMismatchError: ``out`` holds a run made with other settings.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    journal = out / JOURNAL_NAME
    if any(Row.parse(r).needs_model for r in settings.rows) and model_source is None:
        raise InputError("neural planners need a model (--model)")
    old_settings, old = read_journal(journal)
    if old_settings is not None:
        old_settings.check_same(settings, str(journal))
    wanted = {p.key for p in problems.problems}
    finished = {(o.workspace, o.problem): o for o in old if (o.workspace, o.problem) in wanted}
    todo = [p for p in problems.problems if p.key not in finished]
    if on_start is not None:
        on_start(len(finished), len(problems.problems))
    header = {"format": BENCH_JOURNAL_FORMAT, "settings": settings.to_json()}
    workers = None
    t0 = time.perf_counter()
    # A kept journal has its torn last line (read_journal ignored it: its problem runs again) cut before
    # anything is appended, even when it is the first record: left in place, it would become a damaged
    # middle line for every later run.
    with JournalWriter(journal, header, keep=old_settings is not None) as lines:
        if todo:
            workers = open_workers(setup_worker, run_payload(problems.workspaces, settings, model_source),
                                   jobs, len(todo), ray_address)
            try:
                for outcome in run_all(workers, _solve, todo):
                    lines.append({"workspace": outcome.workspace, "problem": outcome.problem,
                                  "task_time_s": outcome.task_time_s, "rows": outcome.rows})
                    finished[(outcome.workspace, outcome.problem)] = outcome
                    if on_result is not None:
                        on_result(outcome)
            finally:
                workers.close()
    wall = time.perf_counter() - t0
    ordered = [finished[p.key] for p in problems.problems if p.key in finished]
    return BenchRun(settings, ordered, len(todo), wall, 1 if workers is None else workers.workers, dict(problems.workspaces))
