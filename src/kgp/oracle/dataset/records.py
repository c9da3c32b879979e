"""The oracle dataset in memory: one finished problem (:class:`OracleRecord`), every problem
as arrays (:class:`OracleDataset`), and :func:`build_dataset` from records."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kgp.files.formats import ORACLE_HUMAN_ARRAYS, ORACLE_PROBLEM_ARRAYS
from kgp.oracle.dataset.settings import OracleSettings
from kgp.oracle.human import OracleMotion
from kgp.world.workspace import Workspace


@dataclass(frozen=True, eq=False)
class OracleRecord:
    """One finished problem: the query and the oracle's outcome.

    Attributes:
        workspace: workspace name.
        index: problem number within the workspace.
        seed: per-problem seed.
        start, goal: [rad], (6,).
        split: ``train`` or ``test``.
        status: ``solved`` | ``timeout`` | ``failed`` | ``approximate`` | ``invalid``.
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
    def from_json(cls, data: dict[str, Any]) -> OracleRecord:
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

    Each per-problem array is named as its key under ``/problems`` (:data:`kgp.files.formats.ORACLE_PROBLEM_ARRAYS`,
    :data:`kgp.files.formats.ORACLE_HUMAN_ARRAYS`), as is the :class:`OracleRecord` field it is made of.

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
        status: (P,) str, ``solved`` | ``timeout`` | ``failed`` | ``approximate`` | ``invalid``.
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
    columns = {key: _column(rows, key, kind, shape) for key, (kind, shape) in ORACLE_PROBLEM_ARRAYS.items()}
    if motion is not None:
        columns.update((key, _column(rows, key, kind, shape)) for key, (kind, shape) in ORACLE_HUMAN_ARRAYS.items())
    return OracleDataset(
        settings=settings,
        workspaces=dict(workspaces),
        **columns,
        offsets=offsets,
        waypoints=np.concatenate(paths) if paths else np.zeros((0, 6)),
        motion=motion,
        attrs=dict(attrs or {}),
    )


#: The numpy dtype of each way of storing an array (:data:`kgp.files.formats.ORACLE_PROBLEM_ARRAYS`).
DTYPES = {"text": str, "int": np.int64, "float": np.float64}


def _column(rows: list[OracleRecord], key: str, kind: str, shape: tuple[int, ...]) -> np.ndarray:
    """The per-problem array ``key`` (P, *shape) of ``rows``: each record's field of that name."""
    return np.array([getattr(r, key) for r in rows], dtype=DTYPES[kind]).reshape(-1, *shape)
