"""Running the oracle: problems out to workers, results back to one writer.

The main process is the only writer. Workers (:mod:`kgp.parallel.pool`: this
process, a local process pool, or Ray tasks on a cluster) first generate the
pending problems, one task per workspace (its reachability roadmap is built once
there), then plan one problem per task with their own checker and send back an
:class:`OracleRecord` (:mod:`kgp.oracle.tasks`). The writer appends each record to the journal (flushed), rewrites the HDF5 file
atomically every ``checkpoint_s`` seconds, and once more at the end, when the
journal is deleted. Rerunning the same command resumes: finished problems are
read back from the file and the journal, and only the rest are planned.

With the worker's motion (``motion``, :class:`kgp.oracle.human.OracleMotion`)
every workspace gets an arm (:func:`kgp.oracle.human.with_arm`) and every
problem a pose of it, which generation, planning and validation all see.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path

from kgp.collision import CollisionChecker
from kgp.contract.ompl import PLANNERS, get_planner
from kgp.contract.result import PlanStatus
from kgp.errors import InputError, SettingsMismatchError
from kgp.files.atomic import output_lock
from kgp.oracle.dataset import OracleRecord, OracleSettings, build_dataset, read_dataset, write_dataset
from kgp.oracle.human import OracleMotion, with_arm
from kgp.oracle.journal import Journal, journal_motion, journal_path, read_journal
from kgp.oracle.tasks import Outcome, run_payload, schedule, setup_worker
from kgp.parallel.pool import open_workers
from kgp.sampling.task_queries import check_queries
from kgp.scenes import disassembly
from kgp.world.workspace import Workspace, load_workspace

log = logging.getLogger(__name__)

#: Seconds between atomic rewrites of the HDF5 file during a run.
CHECKPOINT_S = 30.0
#: Most problems per workspace in one file (docs/formats.md, "Limits"); the paper uses 800.
MAX_PER_WORKSPACE = 100_000
#: Most workspaces of one run (``--workspaces N`` past 12 generates layouts).
MAX_WORKSPACES = 1_000
#: Most problems one run asks for (workspaces x per), so the task list stays small.
MAX_PROBLEMS = 1_000_000
#: Disassembly-template seed of generated workspace ``n`` (1-based) is this plus ``n``.
GENERATED_SEED_BASE = 10_000


#: The shipped training workspaces' folder (ws01.yaml ... ws12.yaml).
SHIPPED_TRAIN = resources.files("kgp") / "assets" / "workspaces" / "train"


def shipped_training_workspaces() -> list[Workspace]:
    """The shipped training workspaces ws01..ws12, in order."""
    files = sorted((entry for entry in SHIPPED_TRAIN.iterdir() if entry.name.endswith(".yaml")), key=lambda e: e.name)
    return [Workspace.from_yaml(entry.read_text(), source=f"workspaces/train/{entry.name}") for entry in files]


def training_workspaces(count: int) -> list[Workspace]:
    """The first ``count`` shipped training workspaces; past those, seeded disassembly layouts ``gen13`` ...."""
    if not 0 <= count <= MAX_WORKSPACES:
        raise InputError(f"--workspaces must be an integer in [0, {MAX_WORKSPACES}], got {count}")
    shipped = shipped_training_workspaces()
    out = shipped[:count]
    for n in range(len(shipped) + 1, count + 1):
        workspace = disassembly(GENERATED_SEED_BASE + n, name=f"gen{n:02d}")
        CollisionChecker(workspace).close()  # rejects a layout cutting into the base
        out.append(workspace)
    return out


def folder_workspaces(folder: Path) -> list[Workspace]:
    """Every ``*.yaml`` workspace directly in ``folder``, in file-name order (problem seeds follow the order)."""
    files = sorted((entry for entry in folder.iterdir() if entry.name.endswith(".yaml") and entry.is_file()),
                   key=lambda entry: entry.name)
    if not files:
        raise InputError(f"--workspaces {folder}: the folder holds no .yaml workspace")
    return [load_workspace(entry) for entry in files]


def resolve_workspaces(specs: Iterable[str]) -> list[Workspace]:
    """``--workspaces`` values, each comma-separated: an integer N (the first N training workspaces), workspace
    YAML files, or folders of them (every ``*.yaml`` in it, in file-name order)."""
    out: list[Workspace] = []
    for spec in specs:
        for part in (p for p in str(spec).split(",") if p.strip()):
            part = part.strip()
            if part.isdigit():
                if len(part) > 7:  # not even int() of a million-digit count
                    raise InputError(f"--workspaces must be an integer in [0, {MAX_WORKSPACES}], got {part[:20]}{'...' if len(part) > 20 else ''}")
                out.extend(training_workspaces(int(part)))
            elif Path(part).is_dir():
                out.extend(folder_workspaces(Path(part)))
            else:
                out.append(load_workspace(part))
    names = [w.name for w in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"workspace name(s) {', '.join(twice)} given twice; every workspace of a run needs its own name")
    if not out:
        raise InputError("no workspaces: pass --workspaces N or workspace YAML files")
    if len(out) > MAX_WORKSPACES:
        raise InputError(f"{len(out)} workspaces; one run takes at most {MAX_WORKSPACES}")
    return out


# -- the writer ----------------------------------------------------------------------
@dataclass(frozen=True)
class RunSummary:
    """What a run did.

    Attributes:
        total: problems the file holds now.
        planned: problems planned by this run (the rest were already done).
        solved: solved problems in the file.
        wall_s: wall time of this run's planning [s].
        planning_time_s: sum of the planned problems' planning times [s].
        task_time_s: sum of the workers' whole task times (generation, planning, validation) [s].
        workers: processes (or Ray CPUs) that planned.
    """

    total: int
    planned: int
    solved: int
    wall_s: float
    planning_time_s: float
    task_time_s: float
    workers: int

    @property
    def parallel_efficiency(self) -> float:
        """Sum of planning times / (wall time x workers)."""
        denominator = self.wall_s * self.workers
        return self.planning_time_s / denominator if denominator > 0 else math.nan


def _merge_workspaces(existing: dict[str, Workspace], wanted: list[Workspace], source: str) -> dict[str, Workspace]:
    """Workspaces of the file plus the requested ones, refusing any that moved or changed."""
    merged = list(existing.items())
    for i, workspace in enumerate(wanted):
        if i < len(merged):
            name, there = merged[i]
            if name != workspace.name or there.to_yaml() != workspace.to_yaml():
                what = "a different layout" if name == workspace.name else f"workspace {name!r}"
                raise SettingsMismatchError(
                    f"{source} holds {what} at workspace position {i + 1} where this run has {workspace.name!r}; "
                    "problem seeds depend on the position, so the same workspaces must come in the same order"
                )
        else:
            if workspace.name in existing:
                raise SettingsMismatchError(f"{source} holds {workspace.name!r} at another position")
            merged.append((workspace.name, workspace))
    return dict(merged)


def _check_same_motion(sha256: str | None, source: str | None, motion: OracleMotion | None, where: str) -> None:
    """Refuse to resume a file (or journal) made with another motion than ``motion`` (or none / one)."""
    mine = None if motion is None else motion.sha256
    if sha256 == mine:
        return
    if sha256 is None:
        raise SettingsMismatchError(f"{where} was planned without a human; drop --motion to resume it, or choose another --out")
    if mine is None:
        raise SettingsMismatchError(
            f"{where} was planned with the worker's motion {source} (sha256 {sha256[:12]}); resume it with --motion and that motion"
        )
    raise SettingsMismatchError(
        f"{where} was planned with another motion ({source}, sha256 {sha256[:12]}) than {motion.source} (sha256 {mine[:12]}); "
        "resume it with the same motion, or choose another --out"
    )


def run_oracle(
    out: str | os.PathLike,
    workspaces: list[Workspace],
    per: int,
    settings: OracleSettings,
    jobs: int = 0,
    ray_address: str | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[Outcome], None] | None = None,
    checkpoint_s: float = CHECKPOINT_S,
    motion: OracleMotion | None = None,
) -> RunSummary:
    """Plan ``per`` problems in each workspace into ``out``, resuming whatever it already holds.

    Args:
        out: the HDF5 file; ``<out>.journal`` sits beside it while a run is unfinished.
        jobs: local worker processes; 0 means all cores. Ignored with ``ray_address``.
        ray_address: run the problems as Ray tasks on this cluster (``auto`` or host:port).
        on_start: called once with (problems already done, problems in the run).
        on_result: called with every finished problem, in the writer.
        motion: the worker's motion; each problem then sees the arm at a seeded time of it
            (workspaces without a ``human:`` section get :func:`kgp.human.default_arm`).

    Raises:
        SettingsMismatchError: ``out`` (or its journal) was made with other settings,
            or with another motion (or with one where this run has none, or the reverse).
    """
    out = Path(out)
    if not 0 <= per <= MAX_PER_WORKSPACE:
        raise InputError(f"--per must be an integer in [0, {MAX_PER_WORKSPACE}] problems per workspace, got {per}")
    if per * len(workspaces) > MAX_PROBLEMS:
        raise InputError(f"{len(workspaces)} workspaces x --per {per} = {per * len(workspaces)} problems; one run asks for at most {MAX_PROBLEMS}")
    if not (math.isfinite(settings.time_limit_s) and 0 < settings.time_limit_s <= 3600):
        raise InputError(f"the time limit must be a number of seconds in (0, 3600], got {settings.time_limit_s}")
    if not 0 <= settings.seed < 2**63:
        raise InputError(f"the seed must be a non-negative int64, got {settings.seed}")
    check_queries(settings.queries, workspaces)
    if settings.convergence is not None and not get_planner(settings.planner).anytime:
        anytime = ", ".join(name for name, spec in PLANNERS.items() if spec.anytime)
        raise InputError(f"--converge {settings.converge} needs an anytime planner ({anytime}); "
                         f"{settings.planner} stops at its first solution: pass --converge off")
    with output_lock(out):  # one writer per file: a second run is refused, not interleaved
        created = not out.exists()
        try:
            return _run_oracle(out, workspaces, per, settings, jobs, ray_address, on_start, on_result, checkpoint_s, motion)
        except BaseException:
            if created:
                _remove_if_empty(out)
            raise


def _remove_if_empty(out: Path) -> None:
    """Remove a file this run created if it holds no problem: a failed start leaves nothing behind."""
    try:
        if out.exists() and not journal_path(out).exists() and len(read_dataset(out)) == 0:
            out.unlink()
    except Exception:  # cleanup must not hide the error being raised
        log.debug("could not check %s for removal", out, exc_info=True)


@dataclass(frozen=True)
class _Resumed:
    """What the file and its journal hold, merged with the workspaces this run asks for."""

    records: dict[tuple[str, int], OracleRecord]
    workspaces: dict[str, Workspace]  # the file's, then the new ones: positions are part of the seeds
    attrs: dict


def _resume(out: Path, journal_file: Path, workspaces: list[Workspace], settings: OracleSettings,
            motion: OracleMotion | None) -> _Resumed:
    """Read ``out`` and its journal back, refusing either if made with other settings or another motion."""
    records: dict[tuple[str, int], OracleRecord] = {}
    known: dict[str, Workspace] = {}
    attrs: dict = {}
    if out.exists():
        existing = read_dataset(out)
        existing.settings.check_same(settings, str(out))
        _check_same_motion(existing.motion.sha256 if existing.motion else None,
                           existing.motion.source if existing.motion else None, motion, str(out))
        known = existing.workspaces
        attrs = existing.attrs
        records.update((r.key, r) for r in existing.records())
    journal_settings, journal_records = read_journal(journal_file)
    if journal_settings is not None:
        journal_settings.check_same(settings, str(journal_file))
        there = journal_motion(journal_file)
        _check_same_motion(there.get("sha256") if there else None, there.get("source") if there else None, motion, str(journal_file))
        records.update((r.key, r) for r in journal_records)
    merged = _merge_workspaces(known, workspaces, str(out))
    unknown = {r.workspace for r in records.values()} - set(merged)
    if unknown:
        # A journal written before its workspaces reached the HDF5 file: they must be requested now.
        raise SettingsMismatchError(f"{journal_file} holds problems of {', '.join(sorted(unknown))}, which this run does not name")
    # the creation time is the first run's, not the last rewrite's
    attrs = {**attrs, "created_utc": attrs.get("created_utc") or datetime.now(timezone.utc).isoformat(timespec="seconds")}
    return _Resumed(records, merged, attrs)


def _run_oracle(out, workspaces, per, settings, jobs, ray_address, on_start, on_result, checkpoint_s, motion) -> RunSummary:
    """:func:`run_oracle` once its lock is held."""
    if motion is not None:
        workspaces = [with_arm(w) for w in workspaces]
    journal_file = journal_path(out)
    resumed = _resume(out, journal_file, workspaces, settings, motion)
    records, merged = resumed.records, resumed.workspaces
    index_of = {name: i for i, name in enumerate(merged)}
    pending: dict[int, list[int]] = {}  # workspace position -> problem indices to plan
    for workspace in workspaces:
        todo = [i for i in range(per) if (workspace.name, i) not in records]
        if todo:
            pending[index_of[workspace.name]] = todo
    planning = sum(len(indices) for indices in pending.values())
    if on_start is not None:
        on_start(len(records), len(records) + planning)

    def checkpoint() -> None:
        write_dataset(out, build_dataset(settings, merged, records.values(), resumed.attrs, motion))

    checkpoint()  # the file opens from the first second on, and holds the journal's records
    if not planning:
        journal_file.unlink(missing_ok=True)
        return RunSummary(len(records), 0, _solved(records), 0.0, 0.0, 0.0, 0)
    journal = Journal(journal_file, settings, None if motion is None else {"sha256": motion.sha256, "source": motion.source})
    workers = open_workers(setup_worker, run_payload(merged, settings, motion), jobs, planning, ray_address)
    planned, planning_time, task_time = 0, 0.0, 0.0
    t0 = last_checkpoint = time.perf_counter()
    try:
        # Ctrl-C or an error ends the loop: what finished is in the journal, and the finally keeps it.
        for outcome in schedule(workers, pending):
            journal.append(outcome.record)
            records[outcome.record.key] = outcome.record
            planned += 1
            planning_time += outcome.record.planning_time_s
            task_time += outcome.task_time_s
            if on_result is not None:
                on_result(outcome)
            if time.perf_counter() - last_checkpoint >= checkpoint_s:
                checkpoint()
                journal.reset()
                last_checkpoint = time.perf_counter()
        wall = time.perf_counter() - t0
    finally:
        workers.close()
        checkpoint()
        journal.remove()
    solved = _solved(records)
    log.info("oracle: %d planned in %.1f s, %d of %d solved", planned, wall, solved, len(records))
    return RunSummary(len(records), planned, solved, wall, planning_time, task_time, workers.workers)


def _solved(records: dict[tuple[str, int], OracleRecord]) -> int:
    return sum(r.status == PlanStatus.SOLVED for r in records.values())
