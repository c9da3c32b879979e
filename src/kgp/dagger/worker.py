"""The worker side of a round: one task per rollout, on the worker layer the oracle and the
benchmark share (:mod:`kgp.parallel`: this process or spawned ones, each with its kept checkers).

Each worker builds the planner once (:func:`setup_worker`); a task rolls one problem out,
chooses its states and labels those no earlier run saved.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.ompl import plan_ompl, seed_ompl
from kgp.dagger.rollout import STREAM, Visit, choose_states, label_seed, roll_out, status_text
from kgp.dagger.settings import RoundSettings
from kgp.errors import SettingsMismatchError
from kgp.oracle.dataset import OracleDataset, OracleRecord
from kgp.parallel.payload import Checking, WorkerPayload
from kgp.parallel.pool import open_workers, run_all
from kgp.robot.metrics import ee_path_length, joint_path_length

#: This worker process's round: its payload and planner (:func:`setup_worker`).
_worker: dict = {}


@dataclass(frozen=True)
class Task:
    """One rollout: problem ``problem`` of the input, its new problems' keys from ``first_index``."""

    position: int
    problem: int
    workspace: str
    start: np.ndarray
    goal: np.ndarray
    human: np.ndarray | None
    human_time_s: float
    first_index: int
    known: dict  # slot -> OracleRecord already labelled (file or journal)


@dataclass(frozen=True)
class Outcome:
    """What a rollout gave: its status, and its chosen states' records (``new``: those labelled now)."""

    position: int
    rollout_status: str
    repair_rounds: int
    records: tuple[OracleRecord, ...]
    new: tuple[OracleRecord, ...]


def round_payload(source: OracleDataset, settings: RoundSettings, model_path: str) -> WorkerPayload:
    """A round's :class:`~kgp.parallel.payload.WorkerPayload`: the input's workspaces, the round's settings, the
    input's joint resolution [rad] and motion check (labels are checked as the input's paths were), the model file."""
    checking = Checking(source.settings.resolution_rad, settings.backend, source.settings.motion_check)
    return WorkerPayload(dict(source.workspaces), settings, checking, model=model_path)


def setup_worker(payload: WorkerPayload, pooled: bool) -> None:
    """Seed OMPL and build the planner in this worker process (:data:`kgp.parallel.pool.Setup`)."""
    from kgp.planner.models import resolve_model
    from kgp.planner.registry import make_planner

    seed_ompl(payload.settings.seed)
    _worker.clear()
    _worker.update(
        payload=payload,
        # the network rolled out from the problem's own ends: kg-b's retreat (kgp.planner.retreat) would move them
        planner=make_planner(payload.settings.planner, model=resolve_model(payload.model, payload.robot), retreat=0.0),
    )


def run_task(task: Task) -> Outcome:
    """Worker task: roll ``task``'s problem out, choose its states, label those not already known."""
    payload: WorkerPayload = _worker["payload"]
    settings = payload.settings
    checker = payload.checker(task.workspace)
    if checker.workspace.human is not None:
        checker = checker.with_human(task.human)  # the arm at the problem's pose (None: a static problem)
    rollout = roll_out(_worker["planner"], checker, task.start, task.goal, settings.rollout_time_s)
    rng = np.random.default_rng([settings.seed, STREAM, settings.round, task.problem])
    records, new = [], []
    for slot, visit in enumerate(choose_states(rollout, settings.states, rng)):
        known = task.known.get(slot)
        if known is not None:
            if not (np.array_equal(known.start, visit.state) and np.array_equal(known.goal, visit.target)):
                raise SettingsMismatchError(
                    f"{task.workspace} problem {task.first_index + slot}: the rollout visited another state than the "
                    "saved round did (another torch, numba or machine?); choose another --out")
            records.append(known)
            continue
        record = _label(checker, task, slot, visit, settings)
        records.append(record)
        new.append(record)
    return Outcome(task.position, rollout.status, rollout.repair_rounds, tuple(records), tuple(new))


def _label(checker: CollisionChecker, task: Task, slot: int, visit: Visit, settings: RoundSettings) -> OracleRecord:
    """Step 3: the oracle's path from ``visit``'s state to its target, as the new problem of ``slot``."""
    result = plan_ompl(checker, visit.state, visit.target, settings.label, settings.time_limit_s, simplify=True)
    solved = bool(result.success)  # exact, starts and ends bit for bit at the state and target, re-validated
    path = np.asarray(result.waypoints, dtype=float) if solved else np.zeros((0, checker.robot.dof))
    return OracleRecord(
        workspace=task.workspace, index=task.first_index + slot, seed=label_seed(settings.seed, settings.round, task.problem, slot),
        start=visit.state, goal=visit.target, split="train", status=status_text(result.status),
        planning_time_s=float(result.planning_time_s),
        cost_ee_m=ee_path_length(path, checker.workspace.base, robot=checker.robot) if solved else math.nan,
        cost_joint_rad=joint_path_length(path) if solved else math.nan,
        waypoints=path,
        human=task.human, human_time_s=task.human_time_s,
    )


def results(tasks: list[Task], jobs: int, payload: WorkerPayload) -> Iterator[Outcome]:
    """Run ``tasks`` on ``jobs`` workers (:func:`kgp.parallel.pool.open_workers`: 0 all cores, 1 this
    process); yield the outcomes as they finish."""
    workers = open_workers(setup_worker, payload, jobs, len(tasks))
    try:
        yield from run_all(workers, run_task, tasks)
    finally:
        workers.close()
