"""A round from files to files: :func:`aggregate` (steps 3 and 4 of a round, and resuming one).

Finished labels go to ``<out>.journal`` (flushed) and the output is rewritten atomically every
:data:`CHECKPOINT_S` seconds, under an exclusive output lock, like ``kgp oracle``'s.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from kgp import __version__
from kgp.dagger.rollout import rollout_problems
from kgp.dagger.rounds import read_rounds, write_augmented
from kgp.dagger.settings import RoundSettings
from kgp.dagger.worker import Outcome, Task, results, round_payload
from kgp.errors import InputError, SettingsMismatchError
from kgp.files.atomic import output_lock
from kgp.model import sha256_file
from kgp.oracle.dataset import OracleDataset, OracleRecord, build_dataset, read_dataset
from kgp.oracle.journal import Journal, journal_header, journal_path, read_journal
from kgp.parallel.payload import WorkerPayload

log = logging.getLogger(__name__)

#: Seconds between atomic rewrites of the output during a round.
CHECKPOINT_S = 30.0


@dataclass(frozen=True)
class RoundSummary:
    """What a round found (also stored in its ``rounds`` entry).

    Attributes:
        round: its number.
        rollouts: problems rolled out.
        rollouts_solved: rollouts the planner solved.
        repair_rounds_mean: repaired planning steps per rollout.
        rollouts_labelled: rollouts that gave at least one state.
        labelled: states labelled (new problems).
        labels_solved: of those, with an exact, re-validated oracle path.
        labelled_now: labels planned by this run (the rest were saved before).
        total: problems in the output file.
        wall_s: this run's wall time [s].
    """

    round: int
    rollouts: int
    rollouts_solved: int
    repair_rounds_mean: float
    rollouts_labelled: int
    labelled: int
    labels_solved: int
    labelled_now: int
    total: int
    wall_s: float

    @classmethod
    def from_entry(cls, entry: dict, total: int, wall_s: float) -> RoundSummary:
        """The summary a finished round stored in its ``rounds`` entry (nothing labelled now)."""
        return cls(int(entry["round"]), int(entry["rollouts"]), int(entry["rollouts_solved"]), float(entry["repair_rounds_mean"]),
                   int(entry["rollouts_labelled"]), int(entry["labelled"]), int(entry["labels_solved"]), labelled_now=0,
                   total=total, wall_s=wall_s)

    def entry(self) -> dict:
        """What the round's ``rounds`` entry stores of it (the per-run figures aside)."""
        return {k: v for k, v in asdict(self).items() if k not in ("round", "labelled_now", "wall_s", "total")}


def aggregate(
    data: str | os.PathLike,
    model: str | os.PathLike,
    out: str | os.PathLike,
    planner: str = "kg-b",
    problems: int = 800,
    states: int = 3,
    label: str = "rrtconnect",
    time_limit_s: float = 1.0,
    rollout_time_s: float = 10.0,
    seed: int = 0,
    backend: str = "fast",
    jobs: int = 1,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[str, int, int], None] | None = None,
    checkpoint_s: float = CHECKPOINT_S,
) -> RoundSummary:
    """One DAgger round: ``data`` (a ``kgp-oracle/1`` file, maybe an earlier round's output) and
    ``model`` (a checkpoint) in, ``out`` (their aggregate) out; rerunning the same call resumes it.

    Args:
        jobs: worker processes (0: all cores).
        on_start: called with (rollouts, labels saved before) once the inputs are checked.
        on_result: called with (rollout status, states labelled, labels solved) per rollout.

    Raises:
        InputError: bad settings, ``out`` is ``data``. FormatError: a bad input file.
        SettingsMismatchError: ``out`` (or its journal) belongs to another round.
    """
    from kgp.planner.models import model_file

    data, out = Path(data), Path(out)
    model_path = model_file(model)
    source = read_dataset(data)
    prior, prior_number = read_rounds(data, source)
    if not model_path.is_file():
        raise InputError(f"{model_path}: no such model checkpoint")
    if out.resolve() == data.resolve():
        raise InputError(f"--out {out} is the input dataset; a round writes a new file beside it")
    settings = RoundSettings(
        round=max((r["round"] for r in prior), default=0) + 1, planner=planner, problems=problems, states=states,
        label=label, time_limit_s=float(time_limit_s), rollout_time_s=float(rollout_time_s), seed=seed, backend=backend,
        data_sha256=sha256_file(data), model_sha256=sha256_file(model_path), data=str(data), model=str(model_path),
    )
    from kgp.backends import check_backend
    from kgp.planner.models import resolve_model

    check_backend(backend)
    resolve_model(model_path, source.settings.robot)  # a bad checkpoint, or one for another robot, is one line here
    if jobs < 0:
        raise InputError(f"--jobs must be >= 0, got {jobs}")
    with output_lock(out):  # one writer per file
        return _aggregate(source, prior, prior_number, settings, model_path, out, jobs, on_start, on_result, checkpoint_s)


def _aggregate(source: OracleDataset, prior: list[dict], prior_number: np.ndarray, settings: RoundSettings,
               model_path: Path, out: Path, jobs: int, on_start, on_result, checkpoint_s: float) -> RoundSummary:
    t0 = time.perf_counter()
    journal_file = journal_path(out)
    known, entry_there, total_there, complete = _earlier(out, settings, journal_file)
    if complete:  # the round is done: the rerun of its command has nothing left to do
        return RoundSummary.from_entry(entry_there, total_there, time.perf_counter() - t0)
    tasks = _tasks(source, settings, known, prior_number)
    if on_start is not None:
        on_start(len(tasks), len(known))
    created = (entry_there or {}).get("created_utc") or datetime.now(timezone.utc).isoformat(timespec="seconds")
    output = _Output(out, source, prior, prior_number, settings, created, dict(known))
    output.save(None)
    journal = Journal(journal_file, source.settings, None, run=settings.to_attrs())
    payload = round_payload(source, settings, str(model_path))
    outcomes, labelled_now = _collect(tasks, jobs, payload, output, journal, on_result, checkpoint_s)
    # a label of an earlier, interrupted run that this run's rollouts no longer choose cannot occur
    # (rollouts are deterministic), but never let one into the file unseen
    chosen_keys = {r.key for o in outcomes for r in o.records}
    output.labels = {k: r for k, r in output.labels.items() if k in chosen_keys}
    records = [r for o in outcomes for r in o.records]
    summary = RoundSummary(
        round=settings.round, rollouts=len(outcomes), rollouts_solved=sum(o.rollout_status == "solved" for o in outcomes),
        repair_rounds_mean=float(np.mean([o.repair_rounds for o in outcomes])) if outcomes else 0.0,
        rollouts_labelled=sum(bool(o.records) for o in outcomes), labelled=len(records),
        labels_solved=sum(r.status == "solved" for r in records), labelled_now=labelled_now,
        total=len(output.originals) + len(output.labels), wall_s=time.perf_counter() - t0,
    )
    output.save(summary.entry())
    journal.remove()
    log.info("round %d: %d rollouts, %d solved, %d states labelled (%d solved)", summary.round, summary.rollouts,
             summary.rollouts_solved, summary.labelled, summary.labels_solved)
    return summary


def _earlier(out: Path, settings: RoundSettings, journal_file: Path) -> tuple[dict, dict | None, int, bool]:
    """What earlier runs of this round left: (their labels by key, from the file and its journal; the file's
    entry of this round, or None; the problems in the file; whether the round is complete there, with no journal).

    Raises:
        SettingsMismatchError: ``out`` is not a round's output, or it or its journal belongs to another round.
    """
    known: dict[tuple[str, int], OracleRecord] = {}
    entry, total = None, 0
    if out.exists():
        there = read_dataset(out)
        rounds_there, number_there = read_rounds(out, there)
        if not rounds_there:
            raise SettingsMismatchError(f"{out} is not the output of a round; choose another --out")
        entry, total = rounds_there[-1], len(there)
        settings.check_same(entry, str(out))
        known.update((r.key, r) for r, n in zip(there.records(), number_there) if n == settings.round)
    header = journal_header(journal_file)
    if entry is not None and entry.get("complete") and header is None:
        return known, entry, total, True
    if header is not None:
        settings.check_same(header.get("run") or {}, str(journal_file))
        _, pending = read_journal(journal_file)
        known.update((r.key, r) for r in pending)
    return known, entry, total, False


def _tasks(source: OracleDataset, settings: RoundSettings, known: dict, number: np.ndarray) -> list[Task]:
    """One task per chosen rollout problem; its labels become new problems of its workspace, numbered on
    from the input's last, ``settings.states`` per rollout, with what earlier runs saved of them."""
    chosen = rollout_problems(source, settings.problems, settings.seed, number)
    first = {name: int(source.index[source.workspace == name].max(initial=-1)) + 1 for name in source.workspaces}
    tasks = []
    for position, p in enumerate(chosen):
        name = str(source.workspace[p])
        first_index = first[name] + position * settings.states
        mine = {k: known[(name, first_index + k)] for k in range(settings.states) if (name, first_index + k) in known}
        tasks.append(Task(position, int(p), name, source.start[p], source.goal[p],
                          None if source.human is None else source.human[p],
                          math.nan if source.human_time_s is None else float(source.human_time_s[p]), first_index, mine))
    return tasks


class _Output:
    """The round's output file, rewritten whole and atomically: the input's problems plus the labels so far."""

    def __init__(self, out: Path, source: OracleDataset, prior: list[dict], prior_number: np.ndarray,
                 settings: RoundSettings, created: str, labels: dict) -> None:
        self.out, self.source, self.prior, self.settings, self.created = out, source, prior, settings, created
        self.originals = source.records()
        self.number_of = {r.key: int(n) for r, n in zip(self.originals, prior_number)}
        self.labels: dict[tuple[str, int], OracleRecord] = labels

    def save(self, summary: dict | None) -> None:
        """Write the file; its round entry is ``complete`` with a ``summary`` (:meth:`RoundSummary.entry`)."""
        entry = {**self.settings.to_attrs(), "kgp_version": __version__, "created_utc": self.created,
                 "complete": summary is not None, **(summary or {})}
        records = self.originals + list(self.labels.values())
        source = self.source
        dataset = build_dataset(source.settings, source.workspaces, records, source.attrs, source.motion)
        number = np.array([self.number_of.get((str(w), int(i)), self.settings.round) for w, i in zip(dataset.workspace, dataset.index)])
        write_augmented(self.out, dataset, number, self.prior + [entry])


def _collect(tasks: list[Task], jobs: int, payload: WorkerPayload, output: _Output, journal: Journal, on_result,
             checkpoint_s: float) -> tuple[list[Outcome], int]:
    """Run the tasks; journal every new label at once and rewrite the output every ``checkpoint_s``;
    returns (the outcomes, labels made now). Whatever stops it, what finished is saved first."""
    outcomes: list[Outcome] = []
    labelled_now = 0
    last = time.monotonic()
    try:
        for outcome in results(tasks, jobs, payload):
            for record in outcome.new:
                journal.append(record)
                output.labels[record.key] = record
            labelled_now += len(outcome.new)
            outcomes.append(outcome)
            if on_result is not None:
                on_result(outcome.rollout_status, len(outcome.records), sum(r.status == "solved" for r in outcome.records))
            if time.monotonic() - last >= checkpoint_s:
                output.save(None)
                journal.reset()
                last = time.monotonic()
    except BaseException:
        output.save(None)  # keep what finished (the journal has it too), then stop
        journal.remove()
        raise
    return outcomes, labelled_now
