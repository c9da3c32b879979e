"""Running the oracle: problems out to workers, results back to one writer.

The main process is the only writer. Workers (a local process pool, or Ray
tasks on a cluster) first generate the pending problems, one task per
workspace (its reachability roadmap is built once there), then plan one
problem per task with their own pybullet checker and send back an
:class:`OracleRecord`. The writer
appends each record to the journal (flushed), rewrites the HDF5 file
atomically every ``checkpoint_s`` seconds, and once more at the end, when the
journal is deleted. Rerunning the same command resumes: finished problems are
read back from the file and the journal, and only the rest are planned.

With the worker's motion (``human``, :class:`kgp.oracle.human.OracleMotion`)
every workspace gets an arm (:func:`kgp.oracle.human.with_arm`) and every
problem a pose of it, which generation, planning and validation all see.
"""

from __future__ import annotations

import collections
import gc
import logging
import math
import multiprocessing
import os
import queue
import signal
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path
from typing import Callable, Iterable, Iterator


from kgp._io import output_lock
from kgp.collision import CollisionChecker
from kgp.errors import InputError, SettingsMismatchError
from kgp.oracle.dataset import OracleRecord, OracleSettings, build_dataset, read_dataset, write_dataset
from kgp.oracle.human import OracleMotion, with_arm
from kgp.oracle.journal import Journal, journal_motion, journal_path, read_journal
from kgp.planning.ompl import get_planner, plan_ompl
from kgp.planning.result import PlanStatus
from kgp.oracle.problems import Problem, make_problem, problem_roadmap
from kgp.scenes import disassembly
from kgp.workspace import Workspace, load_workspace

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


def resolve_workspaces(specs: Iterable[str]) -> list[Workspace]:
    """``--workspaces`` values: an integer N (the first N training workspaces) or workspace YAML files."""
    out: list[Workspace] = []
    for spec in specs:
        for part in (p for p in str(spec).split(",") if p.strip()):
            part = part.strip()
            if part.isdigit():
                if len(part) > 7:  # not even int() of a million-digit count
                    raise InputError(f"--workspaces must be an integer in [0, {MAX_WORKSPACES}], got {part[:20]}{'...' if len(part) > 20 else ''}")
                out.extend(training_workspaces(int(part)))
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


@dataclass(frozen=True)
class Outcome:
    """A finished problem as a worker returns it: the record, its checker work and its wall time [s]."""

    record: OracleRecord
    checks: int
    task_time_s: float


# -- the worker side: module globals hold the run's workspaces and checkers ---------
_worker_workspaces: list[Workspace] = []
_worker_settings: OracleSettings | None = None
_worker_motion: OracleMotion | None = None
_worker_key: str | None = None
_worker_checkers: dict[tuple, CollisionChecker] = {}
#: Checkers a worker keeps open; tasks arrive in workspace order, so a few suffice.
_CHECKERS_KEPT = 4


def _init_worker(
    workspaces: list[Workspace], settings: OracleSettings, motion: OracleMotion | None = None, ignore_interrupt: bool = True
) -> None:
    global _worker_workspaces, _worker_settings, _worker_motion
    if ignore_interrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the writer handles Ctrl-C and stops the pool
        from kgp.geometry.scene import set_threads  # noqa: PLC0415

        set_threads(1)  # one core per worker: the fast checker's threads would fight the other workers
    _worker_workspaces = list(workspaces)
    _worker_settings = settings
    _worker_motion = motion


def _checker(workspace: Workspace, resolution: float, backend: str, motion_check: str = "sampled") -> CollisionChecker:
    """One checker per workspace and checker setting per worker, built on first use.

    The key holds everything that changes what a checker answers: the workspace (its YAML,
    the worker's arm included), the resolution [rad], the backend and the motion check.
    """
    key = (workspace.to_yaml(), float(resolution), backend, motion_check)
    checker = _worker_checkers.get(key)
    if checker is None:
        if len(_worker_checkers) >= _CHECKERS_KEPT:
            oldest = next(iter(_worker_checkers))
            _worker_checkers.pop(oldest).close()
        checker = _worker_checkers[key] = CollisionChecker(workspace, resolution=resolution, backend=backend,
                                                           motion_check=motion_check)
    return checker


def generate_problems(item: tuple[int, tuple[int, ...]]) -> list[Problem]:
    """Worker task: the problems ``indices`` of workspace number ``workspace_index``.

    Each workspace's roadmap is built once here, not once per problem.
    """
    workspace_index, indices = item
    settings = _worker_settings
    assert settings is not None
    checker = _checker(_worker_workspaces[workspace_index], settings.resolution_rad, settings.checker)
    roadmap = problem_roadmap(checker, settings.seed)
    motion = None if _worker_motion is None else _worker_motion.motion
    return [make_problem(checker, settings.seed, workspace_index, i, settings.allow_trivial, roadmap, motion) for i in indices]


def solve_problem(problem: Problem) -> Outcome:
    """Worker task: plan ``problem`` with the run's oracle settings."""
    settings = _worker_settings
    assert settings is not None
    t0 = time.perf_counter()
    checker = _checker(_worker_workspaces[problem.workspace_index], settings.resolution_rad, settings.checker,
                       settings.motion_check)
    if checker.workspace.human is not None:
        checker.set_human(problem.human)  # None parks it: a static problem in a workspace with an arm
    checks_before = checker.checks
    result = plan_ompl(checker, problem.start, problem.goal, settings.planner, settings.time_limit_s, simplify=settings.simplify)
    record = OracleRecord(
        workspace=problem.workspace,
        index=problem.index,
        seed=problem.seed,
        start=problem.start,
        goal=problem.goal,
        split=problem.split,
        status=result.status.value,
        planning_time_s=result.planning_time_s,
        cost_ee_m=result.ee_path_length_m,
        cost_joint_rad=result.joint_path_length_rad,
        waypoints=result.waypoints,  # (0, 6) unless solved
        human=problem.human,
        human_time_s=problem.human_time_s,
    )
    return Outcome(record, checker.checks - checks_before, time.perf_counter() - t0)


# -- backends: ``submit`` a worker task, ``next`` returns (tag, result) of a finished one ------
class _LocalBackend:
    """``jobs`` spawned processes (or this process for ``jobs == 1``)."""

    def __init__(self, workspaces: list[Workspace], settings: OracleSettings, jobs: int, motion: OracleMotion | None = None) -> None:
        self.workers = jobs
        self._pool = None
        self._done: queue.Queue = queue.Queue()
        if jobs == 1:
            _init_worker(workspaces, settings, motion, ignore_interrupt=False)
        else:
            # spawn, not fork: the writer may already run threads (the progress bar) and OMPL.
            context = multiprocessing.get_context("spawn")
            self._pool = context.Pool(jobs, initializer=_init_worker, initargs=(workspaces, settings, motion))

    def submit(self, tag: str, function: Callable, item) -> None:
        if self._pool is None:
            self._done.put((tag, function(item)))
            return
        self._pool.apply_async(
            function, (item,), callback=lambda result: self._done.put((tag, result)),
            error_callback=lambda error: self._done.put(("error", error)),
        )

    def next(self):
        while True:
            try:
                tag, result = self._done.get(timeout=0.5)  # a timeout keeps Ctrl-C responsive
            except queue.Empty:
                continue
            if tag == "error":
                raise result
            return tag, result

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None
            # Release the pool's semaphores now: the CLI ends with os._exit, and the
            # resource tracker would otherwise warn about them on the user's terminal.
            gc.collect()


def _ray_call(function: Callable, workspace_yamls: list[str], settings: dict, motion: OracleMotion | None, item):
    """Ray task body: set up this worker process for the run (once), then run ``function(item)``."""
    global _worker_key
    key = repr((workspace_yamls, settings, None if motion is None else motion.sha256))
    if _worker_key != key:
        _init_worker([Workspace.from_yaml(text) for text in workspace_yamls], OracleSettings(**settings), motion, ignore_interrupt=False)
        _worker_key = key
    return function(item)


class _RayBackend:
    """Ray tasks on an existing cluster (``address``), or on the instance this process already started."""

    def __init__(self, workspaces: list[Workspace], settings: OracleSettings, address: str, motion: OracleMotion | None = None) -> None:
        try:
            import ray  # noqa: PLC0415
        except ImportError:
            raise InputError("--ray needs the optional Ray extra: pip install 'kgp[ray]'") from None
        self._ray = ray
        if not ray.is_initialized():
            ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING)
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote = ray.remote(num_cpus=1)(_ray_call)
        self._workspaces = ray.put([w.to_yaml() for w in workspaces])
        self._settings = settings.to_attrs()
        self._motion = ray.put(motion)
        self._running: dict = {}

    def submit(self, tag: str, function: Callable, item) -> None:
        self._running[self._remote.remote(function, self._workspaces, self._settings, self._motion, item)] = tag

    def next(self):
        ready, _ = self._ray.wait(list(self._running), num_returns=1)
        tag = self._running.pop(ready[0])
        return tag, self._ray.get(ready[0])

    def close(self) -> None:
        for ref in self._running:
            self._ray.cancel(ref, force=True)
        self._running = {}


def _schedule(backend, pending: dict[int, list[int]]) -> Iterator[Outcome]:
    """Run the pending problems on ``backend``; yield each outcome as it arrives.

    One workspace's problems are generated (roadmap and all) while the other
    workers plan the previous workspace's problems, so the roadmaps cost one
    worker's time, not everyone's. At most ``2 x workers`` tasks are in flight,
    so a stop loses little and results stream back in order of completion.
    """
    generate = [(w, tuple(indices)) for w, indices in pending.items()]
    generate.reverse()
    problems: collections.deque[Problem] = collections.deque()
    window = 2 * backend.workers
    in_flight = generating = 0
    while generate or problems or in_flight:
        while in_flight < window:
            if generate and not generating and len(problems) < window:
                backend.submit("generate", generate_problems, generate.pop())
                generating = 1
            elif problems:
                backend.submit("solve", solve_problem, problems.popleft())
            else:
                break
            in_flight += 1
        tag, result = backend.next()
        in_flight -= 1
        if tag == "generate":
            generating = 0
            problems.extend(sorted(result, key=lambda p: p.index))
        else:
            yield result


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


def _check_same_motion(sha256: str | None, source: str | None, human: OracleMotion | None, where: str) -> None:
    """Refuse to resume a file (or journal) made with another motion than ``human`` (or none / one)."""
    mine = None if human is None else human.sha256
    if sha256 == mine:
        return
    if sha256 is None:
        raise SettingsMismatchError(f"{where} was planned without a human; drop --human to resume it, or choose another --out")
    if mine is None:
        raise SettingsMismatchError(
            f"{where} was planned with the worker's motion {source} (sha256 {sha256[:12]}); resume it with --human and that motion"
        )
    raise SettingsMismatchError(
        f"{where} was planned with another motion ({source}, sha256 {sha256[:12]}) than {human.source} (sha256 {mine[:12]}); "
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
    human: OracleMotion | None = None,
) -> RunSummary:
    """Plan ``per`` problems in each workspace into ``out``, resuming whatever it already holds.

    Args:
        out: the HDF5 file; ``<out>.journal`` sits beside it while a run is unfinished.
        jobs: local worker processes; 0 means all cores. Ignored with ``ray_address``.
        ray_address: run the problems as Ray tasks on this cluster (``auto`` or host:port).
        on_start: called once with (problems already done, problems in the run).
        on_result: called with every finished problem, in the writer.
        human: the worker's motion; each problem then sees the arm at a seeded time of it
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
    get_planner(settings.planner)
    with output_lock(out):  # one writer per file: a second run is refused, not interleaved
        created = not out.exists()
        try:
            return _run_oracle(out, workspaces, per, settings, jobs, ray_address, on_start, on_result, checkpoint_s, human)
        except BaseException:
            if created:
                _remove_if_empty(out)
            raise


def _remove_if_empty(out: Path) -> None:
    """Remove a file this run created if it holds no problem: a failed start leaves nothing behind."""
    try:
        if out.exists() and not journal_path(out).exists() and len(read_dataset(out)) == 0:
            out.unlink()
    except Exception:  # noqa: BLE001 - cleanup must not hide the error being raised
        log.debug("could not check %s for removal", out, exc_info=True)


def _run_oracle(out, workspaces, per, settings, jobs, ray_address, on_start, on_result, checkpoint_s, human) -> RunSummary:
    """:func:`run_oracle` once its lock is held."""
    if human is not None:
        workspaces = [with_arm(w) for w in workspaces]
    journal_file = journal_path(out)
    records: dict[tuple[str, int], OracleRecord] = {}
    known: dict[str, Workspace] = {}
    attrs: dict = {}
    if out.exists():
        existing = read_dataset(out)
        existing.settings.check_same(settings, str(out))
        _check_same_motion(existing.motion.sha256 if existing.motion else None,
                           existing.motion.source if existing.motion else None, human, str(out))
        known = existing.workspaces
        attrs = existing.attrs
        records.update((r.key, r) for r in existing.records())
    journal_settings, journal_records = read_journal(journal_file)
    if journal_settings is not None:
        journal_settings.check_same(settings, str(journal_file))
        there = journal_motion(journal_file)
        _check_same_motion(there.get("sha256") if there else None, there.get("source") if there else None, human, str(journal_file))
        records.update((r.key, r) for r in journal_records)
    merged = _merge_workspaces(known, workspaces, str(out))
    unknown = {r.workspace for r in records.values()} - set(merged)
    if unknown:
        # A journal written before its workspaces reached the HDF5 file: they must be requested now.
        raise SettingsMismatchError(f"{journal_file} holds problems of {', '.join(sorted(unknown))}, which this run does not name")
    index_of = {name: i for i, name in enumerate(merged)}
    tasks = [(index_of[w.name], i) for w in workspaces for i in range(per) if (w.name, i) not in records]
    total = len(records) + len(tasks)
    if on_start is not None:
        on_start(len(records), total)

    # the creation time is the first run's, not the last rewrite's
    attrs = {**attrs, "created_utc": attrs.get("created_utc") or datetime.now(timezone.utc).isoformat(timespec="seconds")}

    def checkpoint() -> None:
        write_dataset(out, build_dataset(settings, merged, records.values(), attrs, human))

    checkpoint()  # the file opens from the first second on, and holds the journal's records
    if not tasks:
        journal_file.unlink(missing_ok=True)
        return RunSummary(len(records), 0, sum(r.status == PlanStatus.SOLVED for r in records.values()), 0.0, 0.0, 0.0, 0)
    journal = Journal(journal_file, settings, None if human is None else {"sha256": human.sha256, "source": human.source})
    ordered = list(merged.values())
    pending: dict[int, list[int]] = {}
    for workspace_index, index in tasks:
        pending.setdefault(workspace_index, []).append(index)
    if ray_address is not None:
        backend = _RayBackend(ordered, settings, ray_address, human)
    else:
        workers = jobs if jobs > 0 else (os.cpu_count() or 1)
        backend = _LocalBackend(ordered, settings, min(workers, len(tasks)), human)
    planned = 0
    planning_time = task_time = 0.0
    t0 = time.perf_counter()
    last_checkpoint = time.monotonic()
    try:
        for outcome in _schedule(backend, pending):
            journal.append(outcome.record)
            records[outcome.record.key] = outcome.record
            planned += 1
            planning_time += outcome.record.planning_time_s
            task_time += outcome.task_time_s
            if on_result is not None:
                on_result(outcome)
            if time.monotonic() - last_checkpoint >= checkpoint_s:
                checkpoint()
                journal.reset()
                last_checkpoint = time.monotonic()
        wall = time.perf_counter() - t0
    except BaseException:
        # Ctrl-C or an error: keep what finished (the journal already has it), then stop.
        backend.close()
        checkpoint()
        journal.remove()
        raise
    backend.close()
    checkpoint()
    journal.remove()
    solved = sum(r.status == PlanStatus.SOLVED for r in records.values())
    log.info("oracle: %d planned in %.1f s, %d of %d solved", planned, wall, solved, len(records))
    return RunSummary(len(records), planned, solved, wall, planning_time, task_time, backend.workers)
