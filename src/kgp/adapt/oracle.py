"""The oracle phase of an adaptation: plan the cell's problems until the oracle's share of the budget is spent.

It runs :func:`kgp.oracle.run.run_oracle` (RRT* with the convergence stop, on all cores, resumable)
on the one cell in chunks: a first small chunk measures the machine's rate, the next ones are
sized to what is left of the budget (a chunk's problems are all generated before its first is
planned, so one huge chunk would waste the generation of what the budget never reaches). When the
budget runs out mid-chunk the run is ended from its result callback: the oracle keeps every
finished problem, as on Ctrl-C.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from pathlib import Path

from kgp.adapt.settings import (
    DEFAULT_QUERIES,
    ORACLE_CONVERGE,
    ORACLE_PLANNER,
    ORACLE_TIME_S,
    AdaptProgress,
    AdaptSettings,
)
from kgp.adapt.work import AdaptState
from kgp.contract.result import PlanStatus
from kgp.oracle.dataset import OracleSettings, read_dataset
from kgp.oracle.run import MAX_PER_WORKSPACE, run_oracle
from kgp.sampling.task_queries import check_queries
from kgp.world.workspace import Workspace

log = logging.getLogger(__name__)

#: Problems per worker of the first chunk, which measures the rate.
FIRST_CHUNK_PER_WORKER = 40
#: Fewest and most problems of a later chunk.
MIN_CHUNK, MAX_CHUNK = 20, 2_000
#: A chunk is sized to this many times the problems the rate says fit in what is left.
CHUNK_MARGIN = 1.2
#: No new chunk starts with less than this left of the oracle's budget [s] (a chunk's start costs seconds).
MIN_CHUNK_S = 10.0

Report = Callable[[AdaptProgress], None]


class _BudgetSpent(Exception):
    """Raised from the oracle's result callback once the oracle's budget is spent."""


def query_mode(cell: Workspace, settings: AdaptSettings) -> str:
    """The oracle's query mode, ``settings.queries`` (:data:`DEFAULT_QUERIES` when None).

    Raises:
        InputError: ``task`` or ``mixed`` for a cell without task regions.
    """
    return check_queries(settings.queries or DEFAULT_QUERIES, [cell])


def oracle_settings(cell: Workspace, settings: AdaptSettings) -> OracleSettings:
    """The oracle settings of an adaptation: ``kgp oracle``'s defaults, the adaptation's seed and queries, the cell's robot."""
    return OracleSettings(planner=ORACLE_PLANNER, time_limit_s=ORACLE_TIME_S, converge=ORACLE_CONVERGE, seed=settings.seed,
                          robot=cell.robot, queries=query_mode(cell, settings))


def counts(path: Path) -> tuple[int, int, int]:
    """(problems, solved, solved train-split problems) of the oracle file ``path`` (zeros if there is none)."""
    if not path.exists():
        return 0, 0, 0
    data = read_dataset(path)
    return len(data), int(data.solved.sum()), int((data.solved & (data.split == "train")).sum())


def run_oracle_phase(cell: Workspace, path: Path, state: AdaptState, settings: AdaptSettings, work: Path,
                     report: Report | None) -> None:
    """Plan problems of ``cell`` into ``path`` until the oracle's budget or ``settings.problems`` is reached.

    ``state.oracle_s`` grows by the seconds spent (saved after every chunk, also when interrupted).
    """
    budget = settings.oracle_budget_s
    cap = settings.problems or MAX_PER_WORKSPACE
    have, solved, _ = counts(path)
    workers = settings.jobs or os.cpu_count() or 1
    rate = None  # problems per second of the last whole chunk, its start included
    while have < cap:
        left = budget - state.oracle_s
        if left <= 0 or (rate is not None and left < MIN_CHUNK_S):
            break
        chunk = FIRST_CHUNK_PER_WORKER * workers if rate is None else int(CHUNK_MARGIN * rate * left) + 1
        per = min(cap, have + min(MAX_CHUNK, max(MIN_CHUNK, chunk)))
        started, spent_before = time.perf_counter(), state.oracle_s
        tally = {"done": have, "solved": solved}

        def on_result(outcome, tally=tally, started=started, spent_before=spent_before) -> None:  # this chunk's
            tally["done"] += 1
            tally["solved"] += outcome.record.status == PlanStatus.SOLVED
            elapsed = spent_before + time.perf_counter() - started
            if report is not None:
                report(AdaptProgress("oracle", elapsed, budget, tally["done"], settings.problems, tally["solved"]))
            if elapsed >= budget:
                raise _BudgetSpent()

        try:
            summary = run_oracle(path, [cell], per, oracle_settings(cell, settings), jobs=settings.jobs, on_result=on_result)
        except _BudgetSpent:
            log.info("adapt: the oracle's %.0f s are spent after %d problems", budget, tally["done"])
            break
        finally:
            state.oracle_s = spent_before + time.perf_counter() - started
            state.save(work)
        rate = summary.planned / max(time.perf_counter() - started, 1e-9)
        have, solved = summary.total, summary.solved
        log.info("adapt: oracle chunk to %d problems, %.2f problems/s", per, rate)
