"""One DAgger round (Ross, Gordon & Bagnell 2011) for the neural planners: roll out, label, aggregate.

Imitation learning trains the network only on states the oracle visits; the planner then
drifts into states the oracle never showed it (a repair sliding along a box surface), where
its predictions are worst. A round fixes that from files to files:

1. **Roll out** the neural planner (``kg-b`` by default) on ``problems`` seeded *train-split*
   problems of the oracle's own (the test split and earlier rounds' labels are never rolled
   out), recording every planning step through the planner's ``observer``: the frontier
   state it predicted from, the target it aimed at, whether the prediction was feasible as
   predicted and whether it was accepted.
2. **Choose** up to ``states`` visited states per rollout: first those whose prediction could
   not be repaired (where the rollout failed), then, seeded, among those that needed repair.
   A rollout that solved without repair gives none: the network already does right there.
3. **Label** each chosen state with an oracle continuation from it to the target its branch
   aimed at (the goal for the forward branch, the start for the backward one):
   :func:`kgp.oracle.planners.plan_ompl` with RRTConnect + simplification or RRT*. Only an
   exact, re-validated path is ``solved``; the others are kept with their status (training
   reads solved ones only).
4. **Aggregate**: write the input dataset's problems plus one new train-split problem per
   label, in the same ``kgp-oracle/1`` file format, with ``/problems/round`` (0 for the
   oracle's own problems, ``r`` for round ``r``'s) and the root attribute ``rounds`` (JSON:
   every round's settings, the input dataset's and the model's sha256, and what it found).

Rollouts end by the planner's step and repair budgets, not by the clock (``rollout_time_s``
is generous), so they are deterministic: a resumed round rolls every problem out again,
finds the same states, and labels only those neither the output file nor its journal hold.
Like ``kgp oracle``, finished labels go to ``<out>.journal`` (flushed) and the output is
rewritten atomically every :data:`CHECKPOINT_S` seconds, under an exclusive output lock.
"""

from __future__ import annotations

import json
import logging
import math
import multiprocessing
import os
import time
from dataclasses import asdict, dataclass, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from kgp import __version__
from kgp._io import atomic_path, output_lock
from kgp.collision import CollisionChecker
from kgp.errors import FormatError, InputError, SettingsMismatchError, shown
from kgp.metrics import ee_path_length, joint_path_length
from kgp.model import sha256_file
from kgp.oracle.dataset import OracleDataset, OracleRecord, build_dataset, read_dataset, write_dataset
from kgp.oracle.journal import Journal, journal_header, journal_path, read_journal
from kgp.oracle.planners import plan_ompl

log = logging.getLogger(__name__)

#: The oracle planners a label may come from.
LABEL_PLANNERS = ("rrtconnect", "rrtstar")
#: Seconds between atomic rewrites of the output during a round.
CHECKPOINT_S = 30.0
#: Most rollouts of one round.
MAX_PROBLEMS = 1_000_000
#: Most labelled states per rollout.
MAX_STATES = 100
#: Root attribute (JSON text): one entry per round, oldest first.
ROUNDS_ATTR = "rounds"
#: Optional ``/problems/round`` (P,) int64: 0 for the oracle's problems, r for round r's labels.
ROUND_KEY = "round"
#: Tag of the random stream that picks the rollout problems and the repaired states.
_STREAM = 0xDA66E5


@dataclass(frozen=True)
class RoundSettings:
    """Everything that decides what a round computes; a round is only resumed with equal settings.

    Attributes:
        round: the round's number (1 for the first on an oracle file, previous + 1 after).
        planner: neural planner rolled out (a registry name, e.g. ``kg-b``).
        problems: train-split problems rolled out (all of them if fewer).
        states: most labelled states per rollout.
        label: oracle planner of the labels (``rrtconnect`` with simplification, or ``rrtstar``).
        time_limit_s: the label planner's budget per state [s] (solve; simplification as long again).
        rollout_time_s: the planner's time limit per rollout [s]; generous, so that the step
            budget ends a rollout and a resumed round finds the same states.
        seed: picks the problems and the repaired states; seeds OMPL once per worker.
        checker: collision backend of rollouts and labels (``fast`` or ``pybullet``).
        data_sha256, model_sha256: SHA-256 of the input dataset and model files.
        data, model: those files as given (informative; the digests decide).
    """

    round: int
    planner: str = "kg-b"
    problems: int = 800
    states: int = 3
    label: str = "rrtconnect"
    time_limit_s: float = 1.0
    rollout_time_s: float = 10.0
    seed: int = 0
    checker: str = "fast"
    data_sha256: str = ""
    model_sha256: str = ""
    data: str = ""
    model: str = ""

    def __post_init__(self) -> None:
        from kgp.planner.base import is_neural, planner_names  # noqa: PLC0415

        if not is_neural(self.planner):
            raise InputError(f"--planner {shown(self.planner)} is not a neural planner; allowed: "
                             f"{', '.join(planner_names(neural=True))}")
        if self.label not in LABEL_PLANNERS:
            raise InputError(f"--label must be one of {', '.join(LABEL_PLANNERS)}, got {shown(self.label)}")
        if not 1 <= self.problems <= MAX_PROBLEMS:
            raise InputError(f"--problems must be an integer in [1, {MAX_PROBLEMS}], got {self.problems}")
        if not 1 <= self.states <= MAX_STATES:
            raise InputError(f"--states must be an integer in [1, {MAX_STATES}], got {self.states}")
        for name, value in (("--time", self.time_limit_s), ("--rollout-time", self.rollout_time_s)):
            if not (math.isfinite(value) and 0 < value <= 3600):
                raise InputError(f"{name} must be a number of seconds in (0, 3600], got {value}")
        if not 0 <= self.seed < 2**63:
            raise InputError(f"--seed must be a non-negative int64, got {self.seed}")

    def to_attrs(self) -> dict:
        return asdict(self)

    def check_same(self, there: dict, source: str) -> None:
        """Raise SettingsMismatchError naming every setting (the informative paths aside) that ``there`` differs in."""
        diffs = []
        for f in fields(self):
            if f.name in ("data", "model"):
                continue
            mine, theirs = getattr(self, f.name), there.get(f.name)
            same = (isinstance(theirs, (int, float)) and math.isclose(mine, theirs, rel_tol=0, abs_tol=1e-12)
                    if isinstance(mine, float) else mine == theirs)
            if not same:
                shown_there = theirs[:12] if f.name.endswith("sha256") and isinstance(theirs, str) else theirs
                shown_now = mine[:12] if f.name.endswith("sha256") else mine
                diffs.append(f"{f.name} {shown_there!r} there, {shown_now!r} now")
        if diffs:
            raise SettingsMismatchError(f"{source} was made by another round ({'; '.join(diffs)}); rerun with its "
                                        "settings, data and model to resume it, or choose another --out")


@dataclass(frozen=True)
class Visit:
    """One frontier state of a rollout.

    Attributes:
        state: the frontier the network predicted from [rad], (6,).
        target: what that branch aimed at [rad], (6,).
        step: planning step (from 0).
        branch: 0 forward (from the start), 1 backward (from the goal).
        feasible: the prediction was feasible as predicted.
        accepted: the prediction (repaired if needed) was accepted.
    """

    state: np.ndarray
    target: np.ndarray
    step: int
    branch: int
    feasible: bool
    accepted: bool


@dataclass(frozen=True)
class Rollout:
    """A planner's attempt at one problem and every step it took.

    Attributes:
        status: the planner's result status (``solved``, ``failed``, ``timeout``, ...).
        repair_rounds: planning steps that went through repair.
        visits: every frontier of every planning step, in order.
    """

    status: str
    repair_rounds: int
    visits: tuple[Visit, ...]


def roll_out(planner, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, time_limit: float) -> Rollout:
    """Plan ``start`` -> ``goal`` with the neural ``planner``, recording its visits through ``planner.observer``."""
    visits: list[Visit] = []
    step = [0]

    def observe(frontiers, targets, feasible, accepted) -> None:
        for branch in range(len(frontiers)):
            visits.append(Visit(np.array(frontiers[branch], dtype=float), np.array(targets[branch], dtype=float), step[0],
                                branch, bool(feasible[branch]), bool(accepted[branch])))
        step[0] += 1

    planner.observer = observe
    try:
        result = planner.plan(checker, start, goal, time_limit=time_limit)
    finally:
        planner.observer = None
    return Rollout(_status(result.status), int(result.repair_rounds), tuple(visits))


def choose_states(rollout: Rollout, count: int, rng: np.random.Generator) -> list[Visit]:
    """Up to ``count`` visits to label: the unrepairable ones first, then seeded among those repaired.

    Returned in the order of the rollout (step, then branch). A visit whose prediction was
    feasible as predicted is never chosen: the network already steers well from there.
    """
    failed = [v for v in rollout.visits if not v.feasible and not v.accepted]
    repaired = [v for v in rollout.visits if not v.feasible and v.accepted]
    chosen = failed[-count:]  # the last ones are where the rollout stopped
    room = count - len(chosen)
    if room > 0 and repaired:
        picks = rng.choice(len(repaired), size=min(room, len(repaired)), replace=False)
        chosen += [repaired[i] for i in sorted(picks)]
    return sorted(chosen, key=lambda v: (v.step, v.branch))


def rollout_problems(dataset: OracleDataset, count: int, seed: int, number: np.ndarray | None = None) -> np.ndarray:
    """Indices of ``count`` train-split problems of the oracle's own (round ``number`` 0; all if fewer),
    a seeded choice, in dataset order. Earlier rounds' labels start mid-way and are not rolled out."""
    own = np.ones(len(dataset), dtype=bool) if number is None else np.asarray(number) == 0
    train = np.flatnonzero((dataset.split == "train") & own)
    if len(train) == 0:
        raise InputError("the dataset holds no train-split problem of the oracle's own to roll out")
    rng = np.random.default_rng([seed, _STREAM, 0])
    return np.sort(rng.permutation(train)[: min(count, len(train))])


def label_seed(seed: int, round_: int, problem: int, slot: int) -> int:
    """The per-label seed (a non-negative int64) stored with the new problem."""
    state = np.random.SeedSequence([seed, _STREAM, round_, problem, slot]).generate_state(1, np.uint64)[0]
    return int(state >> np.uint64(1))


# -- rounds and the augmented file -------------------------------------------------------
def read_rounds(path: str | os.PathLike, dataset: OracleDataset | None = None) -> tuple[list[dict], np.ndarray]:
    """The ``rounds`` attribute (a list of dicts; [] for an oracle file) and ``/problems/round`` (P,) int64.

    A file without them is an oracle file: every problem is round 0.
    """
    import h5py  # noqa: PLC0415

    dataset = dataset if dataset is not None else read_dataset(path)
    text = dataset.attrs.get(ROUNDS_ATTR)
    rounds: list = []
    if text is not None:
        try:
            rounds = json.loads(text)
        except (TypeError, ValueError):
            raise FormatError(f"{path}: the {ROUNDS_ATTR!r} attribute is not JSON; the file is damaged") from None
        if not isinstance(rounds, list) or not all(isinstance(r, dict) and isinstance(r.get("round"), int) for r in rounds):
            raise FormatError(f"{path}: the {ROUNDS_ATTR!r} attribute must be a list of rounds; the file is damaged")
    with h5py.File(path, "r") as f:
        node = f["problems"].get(ROUND_KEY)
        if node is None:
            number = np.zeros(len(dataset), dtype=np.int64)
        else:
            if getattr(node, "dtype", None) is None or node.dtype.kind not in "iu" or node.shape != (len(dataset),):
                raise FormatError(f"{path}: /problems/{ROUND_KEY} must hold {len(dataset)} integers; the file is damaged")
            number = node[()].astype(np.int64)
    known = {r["round"] for r in rounds}
    if np.any(number < 0) or not set(np.unique(number).tolist()) <= known | {0}:
        raise FormatError(f"{path}: /problems/{ROUND_KEY} names rounds the {ROUNDS_ATTR!r} attribute does not describe")
    return rounds, number


def write_augmented(path: str | os.PathLike, dataset: OracleDataset, number: np.ndarray, rounds: list[dict]) -> None:
    """``dataset`` via :func:`write_dataset`, plus ``/problems/round`` and the ``rounds`` attribute, atomically."""
    import h5py  # noqa: PLC0415

    with atomic_path(path) as tmp:
        write_dataset(tmp, dataset)
        with h5py.File(tmp, "r+") as f:
            f["problems"].create_dataset(ROUND_KEY, data=np.asarray(number, dtype=np.int64))
            f.attrs[ROUNDS_ATTR] = json.dumps(rounds, allow_nan=False)


# -- the worker side --------------------------------------------------------------------
_worker: dict = {}


@dataclass(frozen=True)
class _Task:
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
class _Outcome:
    position: int
    rollout_status: str
    repair_rounds: int
    records: tuple[OracleRecord, ...]
    new: tuple[OracleRecord, ...]


def _init_worker(workspace_yamls: dict, model_path: str, settings: RoundSettings, resolution: float,
                 in_pool: bool = True) -> None:
    from kgp.planner.base import make_planner  # noqa: PLC0415
    from kgp.planner.models import resolve_model  # noqa: PLC0415
    from kgp.workspace import Workspace  # noqa: PLC0415

    if in_pool:
        import signal  # noqa: PLC0415

        from kgp.geometry.scene import set_threads  # noqa: PLC0415

        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the writer handles Ctrl-C
        set_threads(1)
    from ompl import util as ou  # noqa: PLC0415

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(settings.seed) % (2**31) or 1)
    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    _worker.clear()
    _worker.update(
        workspaces={name: Workspace.from_yaml(text) for name, text in workspace_yamls.items()},
        planner=make_planner(settings.planner, model=resolve_model(model_path)),
        settings=settings, resolution=resolution, checkers={},
    )


def _checker(name: str) -> CollisionChecker:
    checkers = _worker["checkers"]
    if name not in checkers:
        if len(checkers) >= 4:
            checkers.pop(next(iter(checkers))).close()
        checkers[name] = CollisionChecker(_worker["workspaces"][name], resolution=_worker["resolution"],
                                          backend=_worker["settings"].checker)
    return checkers[name]


def _run_task(task: _Task) -> _Outcome:
    """Worker task: roll ``task``'s problem out, choose its states, label those not already known."""
    settings: RoundSettings = _worker["settings"]
    checker = _checker(task.workspace)
    if checker.workspace.human is not None:
        checker = checker.with_human(task.human)  # the arm at the problem's pose (None: a static problem)
    rollout = roll_out(_worker["planner"], checker, task.start, task.goal, settings.rollout_time_s)
    rng = np.random.default_rng([settings.seed, _STREAM, settings.round, task.problem])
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
        result = plan_ompl(checker, visit.state, visit.target, settings.label, settings.time_limit_s, simplify=True)
        solved = bool(result.success)  # exact, starts and ends bit for bit at the state and target, re-validated
        path = np.asarray(result.waypoints, dtype=float) if solved else np.zeros((0, 6))
        record = OracleRecord(
            workspace=task.workspace, index=task.first_index + slot, seed=label_seed(settings.seed, settings.round, task.problem, slot),
            start=visit.state, goal=visit.target, split="train", status=_status(result.status),
            planning_time_s=float(result.planning_time_s),
            cost_ee_m=ee_path_length(path, checker.workspace.base) if solved else math.nan,
            cost_joint_rad=joint_path_length(path) if solved else math.nan,
            waypoints=path,
            human=task.human, human_time_s=task.human_time_s,
        )
        records.append(record)
        new.append(record)
    return _Outcome(task.position, rollout.status, rollout.repair_rounds, tuple(records), tuple(new))


def _status(status) -> str:
    """A result status as the dataset's text (an enum member's value, or the text itself)."""
    return str(getattr(status, "value", status))


def _results(tasks: list[_Task], jobs: int, init_args: tuple) -> Iterator[_Outcome]:
    """Run ``tasks`` here (``jobs == 1``) or in ``jobs`` spawned processes; yield outcomes as they finish."""
    if jobs == 1 or len(tasks) <= 1:
        _init_worker(*init_args, in_pool=False)
        for task in tasks:
            yield _run_task(task)
        return
    # spawn, not fork: the writer may run threads (the progress bar) and OMPL already
    pool = multiprocessing.get_context("spawn").Pool(jobs, initializer=_init_worker, initargs=init_args)
    try:
        yield from pool.imap_unordered(_run_task, tasks, chunksize=1)
    finally:
        pool.terminate()
        pool.join()


# -- the writer ---------------------------------------------------------------------------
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
    checker: str = "fast",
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
    from kgp.planner.models import model_file  # noqa: PLC0415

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
        label=label, time_limit_s=float(time_limit_s), rollout_time_s=float(rollout_time_s), seed=seed, checker=checker,
        data_sha256=sha256_file(data), model_sha256=sha256_file(model_path), data=str(data), model=str(model_path),
    )
    from kgp.backends import check_backend  # noqa: PLC0415
    from kgp.planner.models import resolve_model  # noqa: PLC0415

    check_backend(checker)
    resolve_model(model_path)  # a bad checkpoint is one line here, not a worker's traceback
    if jobs < 0:
        raise InputError(f"--jobs must be >= 0, got {jobs}")
    with output_lock(out):  # one writer per file
        return _aggregate(source, prior, prior_number, settings, model_path, out, jobs, on_start, on_result, checkpoint_s)


def _aggregate(source, prior, prior_number, settings, model_path, out, jobs, on_start, on_result, checkpoint_s) -> RoundSummary:
    t0 = time.perf_counter()
    journal_file = journal_path(out)
    known: dict[tuple[str, int], OracleRecord] = {}
    entry_there: dict | None = None
    if out.exists():
        there = read_dataset(out)
        rounds_there, number_there = read_rounds(out, there)
        if not rounds_there:
            raise SettingsMismatchError(f"{out} is not the output of a round; choose another --out")
        entry_there = rounds_there[-1]
        settings.check_same(entry_there, str(out))
        known.update((r.key, r) for r, n in zip(there.records(), number_there) if n == settings.round)
    header = journal_header(journal_file)
    if entry_there is not None and entry_there.get("complete") and header is None:
        # the round is done: the rerun of its command has nothing left to do
        return RoundSummary(settings.round, *(int(entry_there[k]) for k in ("rollouts", "rollouts_solved")),
                            float(entry_there["repair_rounds_mean"]),
                            *(int(entry_there[k]) for k in ("rollouts_labelled", "labelled", "labels_solved")),
                            labelled_now=0, total=len(there), wall_s=time.perf_counter() - t0)
    if header is not None:
        settings.check_same(header.get("run") or {}, str(journal_file))
        _, pending = read_journal(journal_file)
        known.update((r.key, r) for r in pending)

    chosen = rollout_problems(source, settings.problems, settings.seed, prior_number)
    first = {name: int(source.index[source.workspace == name].max(initial=-1)) + 1 for name in source.workspaces}
    tasks = []
    for position, p in enumerate(chosen):
        name = str(source.workspace[p])
        first_index = first[name] + position * settings.states
        mine = {k: known[(name, first_index + k)] for k in range(settings.states) if (name, first_index + k) in known}
        tasks.append(_Task(position, int(p), name, source.start[p], source.goal[p],
                           None if source.human is None else source.human[p],
                           math.nan if source.human_time_s is None else float(source.human_time_s[p]), first_index, mine))
    if on_start is not None:
        on_start(len(tasks), len(known))
    created = (entry_there or {}).get("created_utc") or datetime.now(timezone.utc).isoformat(timespec="seconds")
    originals = source.records()
    labels: dict[tuple[str, int], OracleRecord] = dict(known)

    def save(summary: dict | None) -> None:
        entry = {**settings.to_attrs(), "kgp_version": __version__, "created_utc": created, "complete": summary is not None,
                 **(summary or {})}
        records = originals + list(labels.values())
        dataset = build_dataset(source.settings, source.workspaces, records, source.attrs, source.motion)
        number_of = {r.key: int(n) for r, n in zip(originals, prior_number)}
        number = np.array([number_of.get((str(w), int(i)), settings.round) for w, i in zip(dataset.workspace, dataset.index)])
        write_augmented(out, dataset, number, prior + [entry])

    save(None)
    journal = Journal(journal_file, source.settings, None, run=settings.to_attrs())
    workers = jobs if jobs > 0 else (os.cpu_count() or 1)
    init_args = ({name: ws.to_yaml() for name, ws in source.workspaces.items()}, str(model_path), settings,
                 source.settings.resolution_rad)
    outcomes: list[_Outcome] = []
    labelled_now = 0
    last = time.monotonic()
    try:
        for outcome in _results(tasks, min(workers, len(tasks)), init_args):
            for record in outcome.new:
                journal.append(record)
                labels[record.key] = record
            labelled_now += len(outcome.new)
            outcomes.append(outcome)
            if on_result is not None:
                on_result(outcome.rollout_status, len(outcome.records), sum(r.status == "solved" for r in outcome.records))
            if time.monotonic() - last >= checkpoint_s:
                save(None)
                journal.reset()
                last = time.monotonic()
    except BaseException:
        save(None)  # keep what finished (the journal has it too), then stop
        journal.remove()
        raise
    # a label of an earlier, interrupted run that this run's rollouts no longer choose cannot occur
    # (rollouts are deterministic), but never let one into the file unseen
    chosen_keys = {r.key for o in outcomes for r in o.records}
    labels = {k: r for k, r in labels.items() if k in chosen_keys}
    records = [r for o in outcomes for r in o.records]
    summary = RoundSummary(
        round=settings.round, rollouts=len(outcomes), rollouts_solved=sum(o.rollout_status == "solved" for o in outcomes),
        repair_rounds_mean=float(np.mean([o.repair_rounds for o in outcomes])) if outcomes else 0.0,
        rollouts_labelled=sum(bool(o.records) for o in outcomes), labelled=len(records),
        labels_solved=sum(r.status == "solved" for r in records), labelled_now=labelled_now,
        total=len(originals) + len(labels), wall_s=time.perf_counter() - t0,
    )
    stored = {k: v for k, v in asdict(summary).items() if k not in ("round", "labelled_now", "wall_s", "total")}
    save(stored)
    journal.remove()
    log.info("round %d: %d rollouts, %d solved, %d states labelled (%d solved)", summary.round, summary.rollouts,
             summary.rollouts_solved, summary.labelled, summary.labels_solved)
    return summary
