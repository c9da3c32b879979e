"""Path files (``kgp-path/1``, JSON): one planned query and its result."""

from __future__ import annotations

import json
import os

import numpy as np

from kgp._io import atomic_write_text
from kgp._read import MAX_PATH_JSON_BYTES, read_bounded_text
from kgp._json import json_number
from kgp.errors import FormatError
from kgp.formats import PATH_FORMAT
from kgp.planning.result import PlanResult


def path_document(result: PlanResult, workspace: str, start, goal) -> dict:
    """The JSON document of ``result`` (see docs/formats.md)."""
    return {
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


def write_path(path: str | os.PathLike, result: PlanResult, workspace: str, start, goal) -> None:
    atomic_write_text(path, json.dumps(path_document(result, workspace, start, goal), indent=1) + "\n")


def read_path(path: str | os.PathLike) -> dict:
    """Load a path file; waypoints come back as an (N, 6) array."""
    try:
        data = json.loads(read_bounded_text(path, MAX_PATH_JSON_BYTES, "path", FormatError))
    except (json.JSONDecodeError, RecursionError):
        raise FormatError(f"{path}: not a JSON file") from None
    if not isinstance(data, dict) or data.get("format") != PATH_FORMAT:
        raise FormatError(f"{path}: not a kgp path file (format must be {PATH_FORMAT!r})")
    data["waypoints"] = np.asarray(data["waypoints"], dtype=float).reshape(-1, 6)
    return data
