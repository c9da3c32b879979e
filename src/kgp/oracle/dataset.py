"""The oracle dataset: problems, their outcomes and paths, in one self-contained HDF5 file.

The layout is described in docs/formats.md ("Oracle dataset"); key names live
in :mod:`kgp.formats`. Paths are stored as the planner's (simplified)
waypoints; consumers densify them (:func:`kgp.metrics.densify`) as needed.
Files are always written whole and atomically, so a reader never sees half of one.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from kgp import __version__
from kgp._io import atomic_path
from kgp.errors import FormatError, InputError, SettingsMismatchError, shown
from kgp.formats import (
    ORACLE_FORMAT,
    ORACLE_HUMAN,
    ORACLE_HUMAN_TIME,
    ORACLE_MOTION,
    ORACLE_MOTION_JOINTS,
    ORACLE_MOTION_SHA256,
    ORACLE_MOTION_SOURCE,
    ORACLE_MOTION_TIMES,
    ORACLE_PATHS,
    ORACLE_PROBLEMS,
    ORACLE_WORKSPACE_INDEX,
    ORACLE_WORKSPACE_YAML,
    ORACLE_WORKSPACES,
)
from kgp.human import HumanMotion
from kgp.oracle.human import OracleMotion
from kgp.workspace import Workspace


@dataclass(frozen=True)
class OracleSettings:
    """Everything that decides what a run computes; a file is only resumed with equal settings.

    Attributes:
        planner: OMPL planner name (see :data:`kgp.oracle.planners.PLANNERS`).
        time_limit_s: solve budget per problem [s].
        simplify: whether OMPL's path simplification ran after each solve.
        seed: run seed; problem seeds derive from it.
        resolution_rad: joint step [rad] of motion validation.
        allow_trivial: whether start/goal pairs joined by a valid straight motion were kept.
        robot: robot model name.
        checker: the collision checker backend (``fast`` or ``pybullet``); a file without the
            attribute was made before there was a choice, with pybullet.
        motion_check: ``sampled`` or ``certified`` (see :class:`kgp.collision.CollisionChecker`);
            a file without it was sampled.
    """

    planner: str = "rrtstar"
    time_limit_s: float = 1.0
    simplify: bool = True
    seed: int = 0
    resolution_rad: float = 0.01
    allow_trivial: bool = False
    robot: str = "ur5e"
    checker: str = "fast"
    motion_check: str = "sampled"

    def to_attrs(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_attrs(cls, attrs: dict[str, Any], source: str) -> "OracleSettings":
        values = {}
        for f in fields(cls):
            if f.name == "checker" and f.name not in attrs:
                values[f.name] = "pybullet"  # made before the fast backend existed
                continue
            if f.name == "motion_check" and f.name not in attrs:
                values[f.name] = "sampled"  # made before certified motion checks existed
                continue
            if f.name not in attrs:
                raise FormatError(f"{source}: missing root attribute {f.name!r}")
            raw = attrs[f.name]
            values[f.name] = _plain(raw, f.type)
        return cls(**values)

    def check_same(self, other: "OracleSettings", source: str) -> None:
        """Raise SettingsMismatchError naming every setting where ``other`` (now) differs from self (file)."""
        diffs = []
        for f in fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            same = math.isclose(mine, theirs, rel_tol=0, abs_tol=1e-12) if isinstance(mine, float) else mine == theirs
            if not same:
                diffs.append(f"{f.name} {mine!r} there, {theirs!r} now")
        if diffs:
            raise SettingsMismatchError(
                f"{source} was made with other settings ({'; '.join(diffs)}); "
                "rerun with the file's settings to resume it, or choose another --out"
            )


def _plain(value: Any, kind: Any) -> Any:
    """HDF5 attribute -> Python value of the dataclass field's type."""
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, np.generic):
        value = value.item()
    kind = kind if isinstance(kind, str) else getattr(kind, "__name__", str(kind))
    return {"str": str, "float": float, "int": int, "bool": bool}.get(kind, lambda v: v)(value)


@dataclass(frozen=True, eq=False)
class OracleRecord:
    """One finished problem: the query and the oracle's outcome.

    Attributes:
        workspace: workspace name.
        index: problem number within the workspace.
        seed: per-problem seed.
        start, goal: [rad], (6,).
        split: ``train`` or ``test``.
        status: ``solved`` | ``failed`` | ``approximate`` | ``invalid``.
        planning_time_s: solve + simplification wall time [s].
        cost_ee_m: flange path length [m] (NaN unless solved).
        cost_joint_rad: joint path length [rad] (NaN unless solved).
        waypoints: (N, 6) [rad]; only solved problems keep theirs in the file, (0, 6) otherwise.
        human: the worker's arm joints (4, 3) [m] the problem was planned around, or None (no human).
        human_time_s: the motion time of that pose [s]; NaN without a human.
    """

    workspace: str
    index: int
    seed: int
    start: np.ndarray
    goal: np.ndarray
    split: str
    status: str
    planning_time_s: float
    cost_ee_m: float
    cost_joint_rad: float
    waypoints: np.ndarray
    human: np.ndarray | None = None
    human_time_s: float = math.nan

    @property
    def key(self) -> tuple[str, int]:
        return (self.workspace, self.index)

    def to_json(self) -> dict[str, Any]:
        # JSON floats are written with repr(), so they round-trip bit for bit.
        out = {
            "workspace": self.workspace,
            "index": self.index,
            "seed": self.seed,
            "start": [float(v) for v in self.start],
            "goal": [float(v) for v in self.goal],
            "split": self.split,
            "status": self.status,
            "planning_time_s": self.planning_time_s,
            "cost_ee_m": None if math.isnan(self.cost_ee_m) else self.cost_ee_m,
            "cost_joint_rad": None if math.isnan(self.cost_joint_rad) else self.cost_joint_rad,
            "waypoints": np.asarray(self.waypoints, dtype=float).tolist(),
        }
        if self.human is not None:  # a static run's lines stay exactly as they were
            out["human"] = np.asarray(self.human, dtype=float).tolist()
            out["human_time_s"] = float(self.human_time_s)
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "OracleRecord":
        return cls(
            workspace=str(data["workspace"]),
            index=int(data["index"]),
            seed=int(data["seed"]),
            start=np.asarray(data["start"], dtype=float),
            goal=np.asarray(data["goal"], dtype=float),
            split=str(data["split"]),
            status=str(data["status"]),
            planning_time_s=float(data["planning_time_s"]),
            cost_ee_m=math.nan if data["cost_ee_m"] is None else float(data["cost_ee_m"]),
            cost_joint_rad=math.nan if data["cost_joint_rad"] is None else float(data["cost_joint_rad"]),
            waypoints=np.asarray(data["waypoints"], dtype=float).reshape(-1, 6),
            human=np.asarray(data["human"], dtype=float).reshape(4, 3) if data.get("human") is not None else None,
            human_time_s=float(data["human_time_s"]) if data.get("human") is not None else math.nan,
        )


@dataclass(frozen=True, eq=False)
class OracleDataset:
    """An oracle dataset in memory. Per-problem arrays have length P, in workspace then index order.

    Attributes:
        settings: the run's settings (root attributes).
        attrs: every root attribute as read (``format``, ``kgp_version``, ``created_utc`` ...).
        workspaces: name -> workspace, in run order.
        workspace: (P,) str, workspace name of each problem.
        index: (P,) int64, problem number within its workspace.
        start: (P, 6) float64 [rad].
        goal: (P, 6) float64 [rad].
        seed: (P,) int64 per-problem seed.
        split: (P,) str, ``train`` | ``test``.
        status: (P,) str, ``solved`` | ``failed`` | ``approximate`` | ``invalid``.
        planning_time_s: (P,) float64 [s].
        cost_ee_m: (P,) float64 [m], NaN unless solved.
        cost_joint_rad: (P,) float64 [rad], NaN unless solved.
        offsets: (P+1,) int64; path ``p`` is ``waypoints[offsets[p]:offsets[p+1]]``.
        waypoints: (W, 6) float64 [rad].
        human: (P, 4, 3) float64 [m] the worker's arm joints of each problem, or None when the file has none.
        human_time_s: (P,) float64 [s] the motion time of each pose, or None.
        motion: the motion the poses were sampled from (``/human``), or None.
    """

    settings: OracleSettings
    workspaces: dict[str, Workspace]
    workspace: np.ndarray
    index: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    seed: np.ndarray
    split: np.ndarray
    status: np.ndarray
    planning_time_s: np.ndarray
    cost_ee_m: np.ndarray
    cost_joint_rad: np.ndarray
    offsets: np.ndarray
    waypoints: np.ndarray
    human: np.ndarray | None = None
    human_time_s: np.ndarray | None = None
    motion: OracleMotion | None = None
    attrs: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.workspace)

    def path(self, p: int) -> np.ndarray:
        """Waypoints of problem ``p`` [rad], (n, 6); n = 0 unless it was solved."""
        return self.waypoints[self.offsets[p] : self.offsets[p + 1]]

    @property
    def solved(self) -> np.ndarray:
        """(P,) bool."""
        return self.status == "solved"

    def records(self) -> list[OracleRecord]:
        return [
            OracleRecord(
                workspace=str(self.workspace[p]),
                index=int(self.index[p]),
                seed=int(self.seed[p]),
                start=self.start[p],
                goal=self.goal[p],
                split=str(self.split[p]),
                status=str(self.status[p]),
                planning_time_s=float(self.planning_time_s[p]),
                cost_ee_m=float(self.cost_ee_m[p]),
                cost_joint_rad=float(self.cost_joint_rad[p]),
                waypoints=self.path(p),
                human=None if self.human is None else self.human[p],
                human_time_s=math.nan if self.human_time_s is None else float(self.human_time_s[p]),
            )
            for p in range(len(self))
        ]


def build_dataset(
    settings: OracleSettings,
    workspaces: dict[str, Workspace],
    records: Iterable[OracleRecord],
    attrs: dict[str, Any] | None = None,
    motion: OracleMotion | None = None,
) -> OracleDataset:
    """Assemble a dataset from records (any order; sorted by workspace order, then index).

    With a ``motion`` (a run with the worker's arm) every record must carry its
    arm pose; without one, none may.
    """
    order = {name: i for i, name in enumerate(workspaces)}
    rows = sorted(records, key=lambda r: (order[r.workspace], r.index))
    posed = sum(r.human is not None for r in rows)
    if posed != (len(rows) if motion is not None else 0):
        what = "a motion, but problems without an arm pose" if motion is not None else "no motion, but problems with arm poses"
        raise ValueError(f"build_dataset: {what} ({posed} of {len(rows)} posed)")
    lengths = [len(r.waypoints) if r.status == "solved" else 0 for r in rows]
    offsets = np.zeros(len(rows) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum(lengths)
    paths = [np.asarray(r.waypoints, dtype=float).reshape(-1, 6) for r, n in zip(rows, lengths) if n]
    return OracleDataset(
        settings=settings,
        workspaces=dict(workspaces),
        workspace=np.array([r.workspace for r in rows], dtype=str),
        index=np.array([r.index for r in rows], dtype=np.int64),
        start=np.array([r.start for r in rows], dtype=float).reshape(-1, 6),
        goal=np.array([r.goal for r in rows], dtype=float).reshape(-1, 6),
        seed=np.array([r.seed for r in rows], dtype=np.int64),
        split=np.array([r.split for r in rows], dtype=str),
        status=np.array([r.status for r in rows], dtype=str),
        planning_time_s=np.array([r.planning_time_s for r in rows], dtype=float),
        cost_ee_m=np.array([r.cost_ee_m for r in rows], dtype=float),
        cost_joint_rad=np.array([r.cost_joint_rad for r in rows], dtype=float),
        offsets=offsets,
        waypoints=np.concatenate(paths) if paths else np.zeros((0, 6)),
        human=None if motion is None else np.array([r.human for r in rows], dtype=float).reshape(-1, 4, 3),
        human_time_s=None if motion is None else np.array([r.human_time_s for r in rows], dtype=float),
        motion=motion,
        attrs=dict(attrs or {}),
    )


def write_dataset(path: str | os.PathLike, dataset: OracleDataset) -> None:
    """Write ``dataset`` to ``path`` as a whole, atomically (old file or new, never half)."""
    import h5py  # noqa: PLC0415

    text = h5py.string_dtype()
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            root = {"kgp_version": __version__, "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")}
            root.update({k: v for k, v in dataset.attrs.items() if k in ("created_utc",)})
            root.update(dataset.settings.to_attrs())
            root["format"] = ORACLE_FORMAT
            for key, value in root.items():
                f.attrs[key] = value
            group = f.create_group(ORACLE_WORKSPACES)
            for i, (name, workspace) in enumerate(dataset.workspaces.items()):
                sub = group.create_group(name)
                sub.attrs[ORACLE_WORKSPACE_YAML] = workspace.to_yaml()
                sub.attrs[ORACLE_WORKSPACE_INDEX] = i
            problems = f.create_group(ORACLE_PROBLEMS)
            for key in ("workspace", "split", "status"):
                problems.create_dataset(key, data=np.asarray(getattr(dataset, key), dtype=object), dtype=text)
            problems.create_dataset("index", data=dataset.index.astype(np.int64))
            problems.create_dataset("seed", data=dataset.seed.astype(np.int64))
            for key in ("start", "goal", "planning_time_s", "cost_ee_m", "cost_joint_rad"):
                problems.create_dataset(key, data=np.asarray(getattr(dataset, key), dtype=np.float64))
            if dataset.human is not None:
                problems.create_dataset(ORACLE_HUMAN, data=np.asarray(dataset.human, dtype=np.float64).reshape(-1, 4, 3))
            if dataset.human_time_s is not None:
                problems.create_dataset(ORACLE_HUMAN_TIME, data=np.asarray(dataset.human_time_s, dtype=np.float64))
            if dataset.motion is not None:
                group = f.create_group(ORACLE_MOTION)
                group.attrs[ORACLE_MOTION_SOURCE] = dataset.motion.source
                group.attrs[ORACLE_MOTION_SHA256] = dataset.motion.sha256
                group.create_dataset(ORACLE_MOTION_TIMES, data=dataset.motion.motion.times)
                group.create_dataset(ORACLE_MOTION_JOINTS, data=dataset.motion.motion.joints)
            paths = f.create_group(ORACLE_PATHS)
            paths.create_dataset("offsets", data=dataset.offsets.astype(np.int64))
            paths.create_dataset("waypoints", data=np.asarray(dataset.waypoints, dtype=np.float64).reshape(-1, 6))


#: Longest a file may keep the HDF5 library busy before it is refused as damaged [s], plus 1 s per 50 MB
#: (``KGP_HDF5_DEADLINE_S`` overrides it).
READ_DEADLINE_S = 20.0


def read_dataset(path: str | os.PathLike) -> OracleDataset:
    """Read an oracle file; FormatError with one clear line for anything that is not one."""
    path = Path(path)
    if not path.exists():
        raise FormatError(f"{path}: no such file")
    _probe(path)
    return _read_dataset(path)


#: What the probe of a multi-threaded process runs in a fresh interpreter: every attribute and dataset read once.
_PROBE = """
import sys, h5py
budget = int(sys.argv[2])
def touch(node):
    for key in node.attrs:
        node.attrs[key]
def visit(name, node):
    touch(node)
    if isinstance(node, h5py.Dataset) and node.shape is not None and node.size * node.dtype.itemsize <= budget:
        node[()]
with h5py.File(sys.argv[1], "r") as f:
    touch(f)
    f.visititems(visit)
"""


def _probe(path: Path) -> None:
    """Read ``path`` once in a child process, and refuse it if the child hangs or crashes.

    Some damaged files (a few flipped bytes were enough) send libhdf5 into an
    endless loop inside one call, with the GIL held: no thread, timer or signal
    handler of this process could stop it, and the command would never return.
    A child can be killed. A single-threaded process forks (cheap: copy on write;
    the file is then read twice, well under a second for kgp's datasets); a
    process with other threads (Ray's, torch's) must not fork, as a child of it
    may crash or deadlock on a lock another thread held, so it starts a fresh
    interpreter that only reads the file with h5py (about 0.3 s).
    """
    import signal  # noqa: PLC0415
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415
    import time  # noqa: PLC0415

    deadline = float(os.environ.get("KGP_HDF5_DEADLINE_S", READ_DEADLINE_S)) + path.stat().st_size / 50e6
    try:
        threads = len(os.listdir("/proc/self/task"))
    except OSError:
        threads = 2  # not Linux: take the safe road
    if hasattr(os, "fork") and threads == 1:
        pid = os.fork()
        if pid == 0:  # the child: read, report nothing (the parent reads again and reports), leave at once
            code = 0
            try:
                _read_dataset(path)
            except BaseException:  # noqa: BLE001
                code = 3
            os._exit(code)
    else:
        budget = str(path.stat().st_size + (1 << 20))
        proc = subprocess.Popen([sys.executable, "-c", _PROBE, str(path), budget], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            proc.wait(timeout=deadline)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise FormatError(f"{path}: the HDF5 library did not finish reading it in {deadline:.0f} s; the file is damaged") from None
        if proc.returncode < 0:
            raise FormatError(f"{path}: the HDF5 library crashed reading it (signal {-proc.returncode}); the file is damaged")
        return
    stop = time.monotonic() + deadline
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            if os.WIFSIGNALED(status):
                raise FormatError(f"{path}: the HDF5 library crashed reading it (signal {os.WTERMSIG(status)}); the file is damaged")
            return
        if time.monotonic() > stop:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise FormatError(f"{path}: the HDF5 library did not finish reading it in {deadline:.0f} s; the file is damaged")
        time.sleep(0.005)


def _read_dataset(path: Path) -> OracleDataset:
    import h5py  # noqa: PLC0415

    try:
        handle = h5py.File(path, "r")
    except OSError:
        raise FormatError(f"{path}: not an HDF5 file, or a truncated one; expected a {ORACLE_FORMAT} dataset") from None
    try:
        with handle as f:
            tag = f.attrs.get("format")
            tag = tag.decode() if isinstance(tag, bytes) else tag
            if tag != ORACLE_FORMAT:
                raise FormatError(f"{path}: format is {shown(tag)}, expected {ORACLE_FORMAT!r} (a `kgp oracle` dataset)")
            _check_sizes(f, path)
            try:
                attrs = {k: _plain(v, "") for k, v in f.attrs.items()}
                settings = OracleSettings.from_attrs(attrs, str(path))
                workspaces_group = f[ORACLE_WORKSPACES]
                named = []
                for name in workspaces_group:
                    sub = workspaces_group[name]
                    ws = Workspace.from_yaml(sub.attrs[ORACLE_WORKSPACE_YAML], source=f"{path}:/{ORACLE_WORKSPACES}/{name}")
                    if ws.name != name:
                        raise FormatError(f"{path}: /{ORACLE_WORKSPACES}/{shown(name)} holds a workspace named {ws.name!r}; the file is damaged")
                    named.append((int(sub.attrs.get(ORACLE_WORKSPACE_INDEX, len(named))), name, ws))
                workspaces = {name: ws for _, name, ws in sorted(named)}
                problems = f[ORACLE_PROBLEMS]
                paths = f[ORACLE_PATHS]

                def strings(key: str) -> np.ndarray:
                    if problems[key].dtype.kind not in "OSU":
                        raise FormatError(f"{path}: /{ORACLE_PROBLEMS}/{key} holds {problems[key].dtype} values, expected text")
                    return np.array(problems[key].asstr()[()], dtype=str)

                dataset = OracleDataset(
                    settings=settings,
                    workspaces=workspaces,
                    workspace=strings("workspace"),
                    index=_numbers(problems, "index", "iu", path),
                    start=_numbers(problems, "start", "fiu", path),
                    goal=_numbers(problems, "goal", "fiu", path),
                    seed=_numbers(problems, "seed", "iu", path),
                    split=strings("split"),
                    status=strings("status"),
                    planning_time_s=_numbers(problems, "planning_time_s", "fiu", path),
                    cost_ee_m=_numbers(problems, "cost_ee_m", "fiu", path),
                    cost_joint_rad=_numbers(problems, "cost_joint_rad", "fiu", path),
                    offsets=_numbers(paths, "offsets", "iu", path),
                    waypoints=_numbers(paths, "waypoints", "fiu", path),
                    human=_numbers(problems, ORACLE_HUMAN, "fiu", path) if ORACLE_HUMAN in problems else None,
                    human_time_s=_numbers(problems, ORACLE_HUMAN_TIME, "fiu", path) if ORACLE_HUMAN_TIME in problems else None,
                    motion=_read_motion(f[ORACLE_MOTION], path) if ORACLE_MOTION in f else None,
                    attrs=attrs,
                )
            except KeyError as exc:
                raise FormatError(f"{path}: missing {exc.args[0] if exc.args else 'a dataset'}; the file is not a complete {ORACLE_FORMAT} dataset") from None
            except (TypeError, ValueError, AttributeError, OverflowError, OSError) as exc:
                # h5py's answers to a node of the wrong kind (a group for a dataset), an unreadable chunk, a value of the wrong type
                raise FormatError(f"{path}: not a readable {ORACLE_FORMAT} dataset ({exc.__class__.__name__}); the file is damaged") from None
    except (OSError, RuntimeError, ValueError, TypeError, KeyError) as exc:
        # h5py reading a damaged structure (attributes, headers) outside the datasets' own checks
        raise FormatError(f"{path}: not a readable {ORACLE_FORMAT} dataset ({exc.__class__.__name__}); the file is damaged") from None
    check_dataset(dataset, str(path))
    return dataset


#: Shapes of the per-problem arrays after the problem axis (P, ...).
_SHAPES = {
    "workspace": (), "index": (), "start": (6,), "goal": (6,), "seed": (), "split": (), "status": (),
    "planning_time_s": (), "cost_ee_m": (), "cost_joint_rad": (), "human": (4, 3), "human_time_s": (),
}
SPLITS = ("train", "test")
STATUSES = ("solved", "failed", "approximate", "invalid")
#: Largest |coordinate| of a stored arm pose [m] (the workspace limit).
_MAX_COORDINATE_M = 100.0


def check_dataset(dataset: OracleDataset, source: str) -> None:
    """Refuse a dataset whose arrays break the format's invariants (docs/formats.md), with one line.

    A damaged file that still parses must not reach training or the benchmark: a
    non-monotonic offset turns paths into garbage slices, a 1e308 waypoint gives a
    NaN loss, duplicate problem keys duplicate benchmark rows, a NaN start crashes a planner.
    """
    from kgp.robot import get_robot  # noqa: PLC0415

    def bad(what: str) -> FormatError:
        return FormatError(f"{source}: {what}; the file is damaged")

    s = dataset.settings
    if not (isinstance(s.time_limit_s, float) and 0 < s.time_limit_s <= 3600):
        raise bad(f"time_limit_s is {shown(s.time_limit_s)}, expected a number in (0, 3600] s")
    if not (1e-6 <= s.resolution_rad <= 1.0):
        raise bad(f"resolution_rad is {shown(s.resolution_rad)}, expected a number in [1e-6, 1] rad")
    if not 0 <= s.seed < 2**63:
        raise bad(f"seed is {shown(s.seed)}, expected a non-negative int64")
    try:
        robot = get_robot(s.robot)
    except InputError:
        raise FormatError(f"{source}: made for robot {shown(s.robot)}, which kgp cannot load here (shipped: ur5e, ur5; "
                          "or a URDF path that must exist)") from None
    p = len(dataset.workspace)
    for key, tail in _SHAPES.items():
        value = getattr(dataset, key)
        if value is not None and np.shape(value) != (p, *tail):
            raise bad(f"/problems/{key} has shape {np.shape(value)}, expected {(p, *tail)}")
    offsets, waypoints = dataset.offsets, dataset.waypoints
    if offsets.shape != (p + 1,) or waypoints.ndim != 2 or waypoints.shape[1] != 6:
        raise bad(f"/paths/offsets has shape {offsets.shape} and /paths/waypoints {waypoints.shape}, expected ({p + 1},) and (W, 6)")
    if offsets[0] != 0 or offsets[-1] != len(waypoints) or np.any(np.diff(offsets) < 0):
        raise bad(f"/paths/offsets must rise from 0 to {len(waypoints)} (the waypoint count) without falling")
    lower, upper = robot.lower_array - 1e-9, robot.upper_array + 1e-9
    for key, values in (("/problems/start", dataset.start), ("/problems/goal", dataset.goal), ("/paths/waypoints", waypoints)):
        if not np.all(np.isfinite(values)) or np.any(values < lower) or np.any(values > upper):
            raise bad(f"{key} holds values that are not finite joint angles within the {robot.name} limits")
    for key, allowed in (("split", SPLITS), ("status", STATUSES)):
        odd = sorted(set(getattr(dataset, key).tolist()) - set(allowed))
        if odd:
            raise bad(f"/problems/{key} holds {shown(odd[0])}; allowed: {', '.join(allowed)}")
    lengths = np.diff(offsets)
    solved = dataset.status == "solved"
    if np.any(lengths[solved] < 2) or np.any(lengths[~solved] != 0):
        raise bad("a solved problem's path must have 2 or more waypoints and any other problem's none")
    if np.any(dataset.index < 0) or np.any(dataset.seed < 0):
        raise bad("/problems/index and /problems/seed must be non-negative")
    keys = set(zip(dataset.workspace.tolist(), dataset.index.tolist()))
    if len(keys) != p:
        raise bad(f"/problems holds {p - len(keys)} repeated (workspace, index) pair(s)")
    times = dataset.planning_time_s
    if not np.all(np.isfinite(times)) or np.any(times < 0):
        raise bad("/problems/planning_time_s must be finite and non-negative")
    for key in ("cost_ee_m", "cost_joint_rad"):
        cost = getattr(dataset, key)
        if np.any(np.isinf(cost)) or np.any(cost < 0) or np.any(np.isnan(cost[solved])):
            raise bad(f"/problems/{key} must be a non-negative number for every solved problem (NaN for the others)")
    if dataset.human is not None and (not np.all(np.isfinite(dataset.human)) or np.any(np.abs(dataset.human) > _MAX_COORDINATE_M)):
        raise bad(f"/problems/{ORACLE_HUMAN} must hold finite arm joints within {_MAX_COORDINATE_M:g} m")
    if dataset.human_time_s is not None and not np.all(np.isfinite(dataset.human_time_s)):
        raise bad(f"/problems/{ORACLE_HUMAN_TIME} must be finite")
    unknown = sorted(set(dataset.workspace.tolist()) - set(dataset.workspaces))
    if unknown:
        raise FormatError(f"{source}: problems name workspace(s) {shown(', '.join(unknown))} that /workspaces does not hold")


def _numbers(group, key: str, kinds: str, path: Path) -> np.ndarray:
    """A numeric dataset as an array: int64 for integer kinds (``"iu"``), else float64; FormatError for another dtype."""
    node = group[key]
    dtype = getattr(node, "dtype", None)
    if dtype is None or dtype.kind not in kinds:
        raise FormatError(f"{path}: {node.name} holds {dtype} values, expected {'integers' if kinds == 'iu' else 'numbers'}; the file is damaged")
    return node[()].astype(np.int64 if kinds == "iu" else np.float64)


def _check_sizes(f, path: Path) -> None:
    """Refuse a file whose datasets claim more bytes than it holds (a damaged shape would make the reader allocate them)."""
    import h5py  # noqa: PLC0415

    budget = path.stat().st_size + (1 << 20)
    found: list[str] = []

    def visit(name, node) -> None:
        if isinstance(node, h5py.Dataset) and not found:
            try:
                size = int(np.prod(node.shape, dtype=object)) * node.dtype.itemsize if node.shape is not None else 0
            except (TypeError, ValueError):
                size = budget + 1
            if size > budget:
                found.append(name)

    try:
        f.visititems(visit)
    except (RuntimeError, OSError, KeyError, ValueError, TypeError):
        raise FormatError(f"{path}: the HDF5 structure is damaged; expected a {ORACLE_FORMAT} dataset") from None
    if found:
        raise FormatError(f"{path}: /{found[0]} claims more data than the file holds; the file is damaged")


def _read_motion(group, path: Path) -> OracleMotion:
    """The ``/human`` group: the motion, its source and its digest (checked against the arrays)."""
    motion = HumanMotion(times=group[ORACLE_MOTION_TIMES][()], joints=group[ORACLE_MOTION_JOINTS][()])
    source = _plain(group.attrs.get(ORACLE_MOTION_SOURCE, ""), "str")
    stored = _plain(group.attrs.get(ORACLE_MOTION_SHA256, ""), "str")
    out = OracleMotion(motion, source)
    if stored and stored != out.sha256:
        raise FormatError(f"{path}: /{ORACLE_MOTION} does not match its own sha256 attribute; the file is damaged")
    return out
