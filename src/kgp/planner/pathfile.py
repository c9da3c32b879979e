"""Path files (``kgp-path/1``, JSON): one planned query and its result."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from kgp.contract.result import PlanResult
from kgp.errors import ConfigurationError, FormatError, shown
from kgp.files.atomic import atomic_write_text
from kgp.files.formats import PATH_FORMAT
from kgp.files.json_values import json_number
from kgp.files.reading import MAX_PATH_JSON_BYTES, read_bounded_text

#: Most waypoints a path file may hold; planned paths have tens (every waypoint is also a
#: trajectory sample, so a path longer than this could not be timed anyway).
MAX_WAYPOINTS = 10_000


def path_document(result: PlanResult, workspace: str, start, goal, robot: str | None = None,
                  workspace_file: str | None = None) -> dict:
    """The JSON document of ``result`` (see docs/formats.md).

    ``robot`` (the workspace's robot) and ``workspace_file`` (the workspace YAML, relative to
    the path file's folder) are written where given, so ``kgp trajectory`` can re-check the path.
    """
    document = {
        "format": PATH_FORMAT,
        "workspace": workspace,
        "planner": result.planner,
        "success": result.success,
        "status": result.status,
        "reason": result.reason,
        "start": [float(v) for v in start],
        "goal": [float(v) for v in goal],
        "waypoints": np.asarray(result.waypoints, dtype=float).tolist(),
        "planning_time_s": float(result.planning_time_s),
        "ee_path_length_m": json_number(result.ee_path_length_m),
        "joint_path_length_rad": json_number(result.joint_path_length_rad),
        "collision_checks": int(result.collision_checks),
        "network_calls": int(result.network_calls),
        "repaired": [list(r) for r in result.repaired],
    }
    if robot is not None:
        document["robot"] = robot
    if workspace_file is not None:
        document["workspace_file"] = workspace_file
    return document


def write_path(path: str | os.PathLike, result: PlanResult, workspace: str, start, goal, robot: str | None = None,
               workspace_file: str | os.PathLike | None = None) -> None:
    """Write the path file; ``workspace_file`` (the workspace YAML it was planned in) is recorded relative to ``path``."""
    where = None
    if workspace_file is not None:
        where = Path(os.path.relpath(Path(workspace_file).absolute(), Path(path).absolute().parent)).as_posix()
    atomic_write_text(path, json.dumps(path_document(result, workspace, start, goal, robot, where), indent=1) + "\n")


def read_path(path: str | os.PathLike) -> dict:
    """Load and check a path file: the keys kgp reads have their types, and ``waypoints`` comes
    back as a (W, J) float array [rad] (J: the rows' common length, not yet checked against a
    robot; see :func:`robot_waypoints`). Every refusal is one FormatError line naming ``path``."""
    try:
        data = json.loads(read_bounded_text(path, MAX_PATH_JSON_BYTES, "path", FormatError))
    except (json.JSONDecodeError, RecursionError):
        raise FormatError(f"{path}: not a JSON file") from None
    if not isinstance(data, dict) or data.get("format") != PATH_FORMAT:
        raise FormatError(f"{path}: not a kgp path file (format must be {PATH_FORMAT!r})")
    for key, kinds, allowed in (("success", (bool,), "true or false"), ("status", (str,), "a string"),
                                ("workspace", (str,), "the workspace's name"), ("planner", (str,), "a planner's name"),
                                ("robot", (str, type(None)), "a robot's name or URDF path"),
                                ("workspace_file", (str, type(None)), "the workspace file's path, relative to this file")):
        if key in data and not isinstance(data[key], kinds):
            raise FormatError(f"{path}: {key} must be {allowed}, got {shown(data[key])}")
    if "waypoints" not in data:
        raise FormatError(f"{path}: no waypoints (a list of rows of joint values [rad])")
    data["waypoints"] = _waypoints(data["waypoints"], path)
    return data


def _waypoints(raw, path) -> np.ndarray:
    """``raw`` as a (W, J) array of finite numbers, or FormatError."""
    rule = "waypoints must be a list of rows, one per waypoint, each a list of joint values [rad] of one length"
    if not isinstance(raw, list) or not all(isinstance(row, list) for row in raw):
        raise FormatError(f"{path}: {rule}, got {shown(raw)}")
    if len(raw) > MAX_WAYPOINTS:
        raise FormatError(f"{path}: {len(raw)} waypoints; a path file holds at most {MAX_WAYPOINTS:,}")
    if not raw:
        return np.zeros((0, 0))
    lengths = sorted({len(row) for row in raw})
    if len(lengths) > 1 or lengths[0] == 0:
        raise FormatError(f"{path}: {rule}; its rows have {', '.join(map(str, lengths[:6]))} values")
    for i, row in enumerate(raw):
        bad = next((v for v in row if isinstance(v, bool) or not isinstance(v, (int, float))), None)
        if bad is not None:
            raise FormatError(f"{path}: waypoint {i} holds {shown(bad)}; joint values are numbers [rad]")
    try:
        waypoints = np.array(raw, dtype=float)
    except OverflowError:  # an integer beyond any float
        raise FormatError(f"{path}: a waypoint holds a number beyond any float") from None
    if not np.all(np.isfinite(waypoints)):
        raise FormatError(f"{path}: a waypoint holds a NaN or infinite joint value")
    return waypoints


def robot_waypoints(waypoints: np.ndarray, robot, path) -> np.ndarray:
    """``waypoints`` (W, J) checked against ``robot``: one column per joint (J == ``robot.dof``) and every
    waypoint within the joint limits; ConfigurationError (one line naming ``path``) otherwise."""
    if len(waypoints) and waypoints.shape[1] != robot.dof:
        raise ConfigurationError(f"{path}: its waypoints have {waypoints.shape[1]} joint values each; the {robot_name(robot)} "
                                 f"has {robot.dof} joints (one row per waypoint, one value per joint)")
    outside = np.flatnonzero(~robot.within_limits(waypoints)) if len(waypoints) else []
    if len(outside):
        robot.validate(waypoints[outside[0]], f"{path}: waypoint {outside[0]}")
    return waypoints


def robot_name(robot) -> str:
    """A robot as a message names it: ``ur5e``, or the URDF's file name."""
    return Path(robot.name).name if robot.urdf else robot.name
