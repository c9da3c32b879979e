"""The invariants of an oracle dataset (docs/formats.md, "Oracle dataset"): :func:`check_dataset`.

A damaged file that still parses must not reach training or the benchmark: a non-monotonic
offset turns paths into garbage slices, a 1e308 waypoint gives a NaN loss, duplicate problem
keys duplicate benchmark rows, a NaN start crashes a planner.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from kgp.errors import FormatError, InputError, shown
from kgp.files.formats import (
    ORACLE_HUMAN,
    ORACLE_HUMAN_ARRAYS,
    ORACLE_HUMAN_TIME,
    ORACLE_PATH_KEYS,
    ORACLE_PATHS,
    ORACLE_PROBLEM_ARRAYS,
    ORACLE_PROBLEMS,
)
from kgp.oracle.dataset.records import OracleDataset
from kgp.oracle.dataset.settings import OracleSettings

SPLITS = ("train", "test")
#: An OMPL solve's statuses (docs/formats.md, "Planning statuses"); older files hold ``failed`` for a timeout too.
STATUSES = ("solved", "timeout", "failed", "approximate", "invalid")
#: Largest |coordinate| of a stored arm pose [m] (the workspace limit).
_MAX_COORDINATE_M = 100.0
#: Where the arrays live in the file, for the messages.
_PROBLEMS = f"/{ORACLE_PROBLEMS}"
_OFFSETS, _WAYPOINTS = (f"/{ORACLE_PATHS}/{key}" for key in ORACLE_PATH_KEYS)


def check_dataset(dataset: OracleDataset, source: str) -> None:
    """Refuse a dataset whose arrays break the format's invariants, with one line (:class:`FormatError`)."""

    def bad(what: str) -> FormatError:
        return FormatError(f"{source}: {what}; the file is damaged")

    robot = _check_settings(dataset.settings, source, bad)
    p = len(dataset.workspace)
    for key, (_, tail) in {**ORACLE_PROBLEM_ARRAYS, **ORACLE_HUMAN_ARRAYS}.items():
        value = getattr(dataset, key)
        if value is not None and np.shape(value) != (p, *tail):
            raise bad(f"{_PROBLEMS}/{key} has shape {np.shape(value)}, expected {(p, *tail)}")
    offsets, waypoints = dataset.offsets, dataset.waypoints
    if offsets.shape != (p + 1,) or waypoints.ndim != 2 or waypoints.shape[1] != 6:
        raise bad(f"{_OFFSETS} has shape {offsets.shape} and {_WAYPOINTS} {waypoints.shape}, expected ({p + 1},) and (W, 6)")
    if offsets[0] != 0 or offsets[-1] != len(waypoints) or np.any(np.diff(offsets) < 0):
        raise bad(f"{_OFFSETS} must rise from 0 to {len(waypoints)} (the waypoint count) without falling")
    lower, upper = robot.lower_array - 1e-9, robot.upper_array + 1e-9
    for key, values in ((f"{_PROBLEMS}/start", dataset.start), (f"{_PROBLEMS}/goal", dataset.goal), (_WAYPOINTS, waypoints)):
        if not np.all(np.isfinite(values)) or np.any(values < lower) or np.any(values > upper):
            raise bad(f"{key} holds values that are not finite joint angles within the {robot.name} limits")
    _check_problems(dataset, bad)
    unknown = sorted(set(dataset.workspace.tolist()) - set(dataset.workspaces))
    if unknown:
        raise FormatError(f"{source}: problems name workspace(s) {shown(', '.join(unknown))} that /workspaces does not hold")


def _check_settings(s: OracleSettings, source: str, bad: Callable[[str], FormatError]):
    """The root attributes' ranges; returns the robot they name."""
    from kgp.robot import get_robot

    if not (isinstance(s.time_limit_s, float) and 0 < s.time_limit_s <= 3600):
        raise bad(f"time_limit_s is {shown(s.time_limit_s)}, expected a number in (0, 3600] s")
    if not (1e-6 <= s.resolution_rad <= 1.0):
        raise bad(f"resolution_rad is {shown(s.resolution_rad)}, expected a number in [1e-6, 1] rad")
    if not 0 <= s.seed < 2**63:
        raise bad(f"seed is {shown(s.seed)}, expected a non-negative int64")
    try:
        return get_robot(s.robot)
    except InputError:
        raise FormatError(f"{source}: made for robot {shown(s.robot)}, which kgp cannot load here (shipped: ur5e, ur5; "
                          "or a URDF path that must exist)") from None


def _check_problems(dataset: OracleDataset, bad: Callable[[str], FormatError]) -> None:
    """The per-problem values: allowed texts, path lengths by status, unique keys, times, costs, arm poses."""
    for key, allowed in (("split", SPLITS), ("status", STATUSES)):
        odd = sorted(set(getattr(dataset, key).tolist()) - set(allowed))
        if odd:
            raise bad(f"{_PROBLEMS}/{key} holds {shown(odd[0])}; allowed: {', '.join(allowed)}")
    lengths = np.diff(dataset.offsets)
    solved = dataset.status == "solved"
    if np.any(lengths[solved] < 2) or np.any(lengths[~solved] != 0):
        raise bad("a solved problem's path must have 2 or more waypoints and any other problem's none")
    if np.any(dataset.index < 0) or np.any(dataset.seed < 0):
        raise bad(f"{_PROBLEMS}/index and {_PROBLEMS}/seed must be non-negative")
    keys = set(zip(dataset.workspace.tolist(), dataset.index.tolist()))
    if len(keys) != len(dataset):
        raise bad(f"{_PROBLEMS} holds {len(dataset) - len(keys)} repeated (workspace, index) pair(s)")
    times = dataset.planning_time_s
    if not np.all(np.isfinite(times)) or np.any(times < 0):
        raise bad(f"{_PROBLEMS}/planning_time_s must be finite and non-negative")
    for key in ("cost_ee_m", "cost_joint_rad"):
        cost = getattr(dataset, key)
        if np.any(np.isinf(cost)) or np.any(cost < 0) or np.any(np.isnan(cost[solved])):
            raise bad(f"{_PROBLEMS}/{key} must be a non-negative number for every solved problem (NaN for the others)")
    human = dataset.human
    if human is not None and (not np.all(np.isfinite(human)) or np.any(np.abs(human) > _MAX_COORDINATE_M)):
        raise bad(f"{_PROBLEMS}/{ORACLE_HUMAN} must hold finite arm joints within {_MAX_COORDINATE_M:g} m")
    if dataset.human_time_s is not None and not np.all(np.isfinite(dataset.human_time_s)):
        raise bad(f"{_PROBLEMS}/{ORACLE_HUMAN_TIME} must be finite")
