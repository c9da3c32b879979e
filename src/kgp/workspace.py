"""Workspaces: the robot's base, a set of named box obstacles and, optionally, a
human worker's arm, stored as YAML.

A workspace is a value (a frozen dataclass), validated where it enters the
program; every error names the file, the field and what is allowed.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from kgp._io import atomic_write_text
from kgp.errors import WorkspaceError
from kgp.formats import (
    BOX_KEYS,
    BOX_REQUIRED,
    HUMAN_KEYS,
    HUMAN_REQUIRED,
    WORKSPACE_FORMAT,
    WORKSPACE_FORMAT_V2,
    WORKSPACE_KEYS,
    WORKSPACE_KEYS_V2,
)
from kgp.human import HumanArm
from kgp.robot import BASE_SHAPE

#: Corner signs in a fixed order, so the graph's obstacle nodes are stable.
_CORNER_SIGNS = np.array(
    [[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)]
)


def rpy_matrix(rpy) -> np.ndarray:
    """Rotation matrix of fixed-axis roll, pitch, yaw [rad]: ``Rz(y) @ Ry(p) @ Rx(r)``."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class Box:
    """A box obstacle.

    Attributes:
        name: unique within its workspace.
        center: box centre in the world frame [m], (3,).
        size: full extents along the box's own x, y, z [m], (3,), all > 0.
        rpy: orientation as fixed-axis roll, pitch, yaw [rad], (3,).
    """

    name: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise WorkspaceError(f"obstacle name must be a non-empty string, got {self.name!r}")
        for label, value in (("center", self.center), ("size", self.size), ("rpy", self.rpy)):
            values = _three_numbers(value, f"obstacle {self.name!r}: {label}")
            object.__setattr__(self, label, values)
        if any(s <= 0 for s in self.size):
            raise WorkspaceError(f"obstacle {self.name!r}: size must be 3 positive numbers [m], got {list(self.size)}")

    @property
    def rotation(self) -> np.ndarray:
        return rpy_matrix(self.rpy)

    def corners(self) -> np.ndarray:
        """The 8 corners in the world frame [m], shape (8, 3), in a fixed order."""
        half = np.asarray(self.size) / 2
        return np.asarray(self.center) + (_CORNER_SIGNS * half) @ self.rotation.T

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point [m] (N, 3) lies inside the box (boundary excluded); (N,)."""
        local = (np.atleast_2d(points) - np.asarray(self.center)) @ self.rotation
        return np.all(np.abs(local) < np.asarray(self.size) / 2, axis=-1)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "center": list(self.center), "size": list(self.size)}
        if any(self.rpy):
            out["rpy"] = list(self.rpy)
        return out


@dataclass(frozen=True)
class Workspace:
    """A robot cell: the robot, where its base stands, and the box obstacles.

    Attributes:
        name: identifier, stored in datasets and reports.
        robot: robot model name (only ``ur5e``).
        base: robot base position in the world frame [m], (3,).
        obstacles: the boxes, names unique.
        human: the worker's arm, or None (a workspace without a human is written as format /1).
    """

    name: str
    obstacles: tuple[Box, ...] = field(default_factory=tuple)
    robot: str = "ur5e"
    base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    human: HumanArm | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise WorkspaceError(f"workspace name must be a non-empty string, got {self.name!r}")
        if self.human is not None and not isinstance(self.human, HumanArm):
            raise WorkspaceError(f"human must be a HumanArm value or None, got {type(self.human).__name__}")
        if self.robot != "ur5e":
            raise WorkspaceError(f"robot must be 'ur5e', got {self.robot!r}")
        object.__setattr__(self, "base", _three_numbers(self.base, "base"))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        seen: set[str] = set()
        for box in self.obstacles:
            if not isinstance(box, Box):
                raise WorkspaceError(f"obstacles must be Box values, got {type(box).__name__}")
            if box.name in seen:
                raise WorkspaceError(f"obstacle name {box.name!r} is used twice; names must be unique")
            seen.add(box.name)
        axis = np.array([[0.0, 0.0, z] for z in np.linspace(BASE_SHAPE.z0 + 0.005, BASE_SHAPE.z1, 10)])
        axis += np.asarray(self.base)
        for box in self.obstacles:
            if np.any(box.contains(axis)):
                raise WorkspaceError(
                    f"obstacle {box.name!r} swallows the robot base at {list(self.base)}; "
                    "the base may rest on a box but not sit inside one"
                )

    def corners(self) -> np.ndarray:
        """Corners of every obstacle [m], shape (K, 8, 3), in obstacle order."""
        if not self.obstacles:
            return np.zeros((0, 8, 3))
        return np.stack([box.corners() for box in self.obstacles])

    def to_dict(self, relative_to: str | os.PathLike | None = None) -> dict[str, Any]:
        """The YAML mapping; an absolute ``human.motion`` is written relative to ``relative_to`` (a folder)."""
        out: dict[str, Any] = {
            "format": WORKSPACE_FORMAT if self.human is None else WORKSPACE_FORMAT_V2,
            "name": self.name,
            "robot": self.robot,
            "base": list(self.base),
            "obstacles": [box.to_dict() for box in self.obstacles],
        }
        if self.human is not None:
            human = self.human.to_dict()
            if relative_to is not None and "motion" in human and os.path.isabs(human["motion"]):
                human["motion"] = Path(os.path.relpath(human["motion"], relative_to)).as_posix()
            out["human"] = human
        return out

    def to_yaml(self, relative_to: str | os.PathLike | None = None) -> str:
        return yaml.safe_dump(self.to_dict(relative_to), sort_keys=False, default_flow_style=None)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<workspace>", base_dir: str | os.PathLike | None = None) -> "Workspace":
        """Build and validate a workspace; errors start with ``source``.

        A relative ``human.motion`` is resolved against ``base_dir`` (the YAML
        file's folder) and must exist there; without ``base_dir`` it is kept as given.
        """
        try:
            return _from_dict(data, base_dir)
        except WorkspaceError as exc:
            raise WorkspaceError(f"{source}: {exc}") from None

    @classmethod
    def from_yaml(cls, text: str, source: str = "<workspace>", base_dir: str | os.PathLike | None = None) -> "Workspace":
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            raise WorkspaceError(f"{source}: not valid YAML{where}") from None
        return cls.from_dict(data, source, base_dir)


def _three_numbers(value: Any, label: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise WorkspaceError(f"{label} must be a list of 3 numbers, got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise WorkspaceError(f"{label} must be a list of 3 numbers, got {value!r}")
        if not math.isfinite(float(v)):
            raise WorkspaceError(f"{label} must be finite numbers, got {value!r}")
        out.append(float(v))
    return (out[0], out[1], out[2])


def _from_dict(data: Any, base_dir: str | os.PathLike | None = None) -> Workspace:
    if not isinstance(data, dict):
        raise WorkspaceError("a workspace file must be a YAML mapping with keys " + ", ".join(WORKSPACE_KEYS))
    version2 = data.get("format") == WORKSPACE_FORMAT_V2
    if "human" in data and data.get("format") == WORKSPACE_FORMAT:
        raise WorkspaceError(f"the human section needs format {WORKSPACE_FORMAT_V2!r}; this file says {WORKSPACE_FORMAT!r}")
    if data.get("format") not in (WORKSPACE_FORMAT, WORKSPACE_FORMAT_V2):
        raise WorkspaceError(f"format must be {WORKSPACE_FORMAT!r} or {WORKSPACE_FORMAT_V2!r}, got {data.get('format')!r}")
    keys = WORKSPACE_KEYS_V2 if version2 else WORKSPACE_KEYS
    unknown = sorted(set(data) - set(keys))
    if unknown:
        raise WorkspaceError(f"unknown key(s) {', '.join(map(str, unknown))}; allowed: {', '.join(keys)}")
    for key in ("name",):
        if key not in data:
            raise WorkspaceError(f"missing key {key!r}")
    obstacles_raw = data.get("obstacles", [])
    if obstacles_raw is None:
        obstacles_raw = []
    if not isinstance(obstacles_raw, list):
        raise WorkspaceError("obstacles must be a list of boxes")
    boxes = []
    for index, raw in enumerate(obstacles_raw):
        label = f"obstacles[{index}]"
        if not isinstance(raw, dict):
            raise WorkspaceError(f"{label} must be a mapping with keys {', '.join(BOX_KEYS)}")
        unknown = sorted(set(raw) - set(BOX_KEYS))
        if unknown:
            raise WorkspaceError(f"{label}: unknown key(s) {', '.join(map(str, unknown))}; allowed: {', '.join(BOX_KEYS)}")
        missing = [k for k in BOX_REQUIRED if k not in raw]
        if missing:
            raise WorkspaceError(f"{label}: missing key(s) {', '.join(missing)}")
        try:
            boxes.append(Box(name=raw["name"], center=raw["center"], size=raw["size"], rpy=raw.get("rpy", (0.0, 0.0, 0.0))))
        except WorkspaceError as exc:
            raise WorkspaceError(f"{label}: {exc}") from None
    human = _human_from_dict(data["human"], base_dir) if data.get("human") is not None else None
    return Workspace(
        name=str(data["name"]) if data["name"] is not None else "",
        robot=data.get("robot", "ur5e"),
        base=data.get("base", (0.0, 0.0, 0.0)),
        obstacles=tuple(boxes),
        human=human,
    )


def _human_from_dict(raw: Any, base_dir: str | os.PathLike | None) -> HumanArm:
    if not isinstance(raw, dict):
        raise WorkspaceError(f"human must be a mapping with keys {', '.join(HUMAN_KEYS)}")
    unknown = sorted(set(raw) - set(HUMAN_KEYS))
    if unknown:
        raise WorkspaceError(f"human: unknown key(s) {', '.join(map(str, unknown))}; allowed: {', '.join(HUMAN_KEYS)}")
    missing = [k for k in HUMAN_REQUIRED if k not in raw]
    if missing:
        raise WorkspaceError(f"human: missing key(s) {', '.join(missing)}")
    motion = raw.get("motion")
    if motion is not None:
        if not isinstance(motion, str) or not motion:
            raise WorkspaceError(f"human.motion must be a path to a motion CSV (relative to this file), got {motion!r}")
        if base_dir is not None:
            resolved = Path(base_dir) / motion
            if not resolved.is_file():
                raise WorkspaceError(f"human.motion: no such motion file {resolved}")
            motion = str(resolved)
    defaults = HumanArm(shoulder=(0.0, 0.0, 0.0))
    return HumanArm(
        shoulder=raw["shoulder"],
        upper_arm=raw.get("upper_arm", defaults.upper_arm),
        forearm=raw.get("forearm", defaults.forearm),
        hand=raw.get("hand", defaults.hand),
        radii=raw.get("radii", defaults.radii),
        side=raw.get("side", defaults.side),
        motion=motion,
    )


def load_workspace(path: str | os.PathLike) -> Workspace:
    """Read and validate a workspace YAML file."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise WorkspaceError(f"{path}: no such workspace file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise WorkspaceError(f"{path}: cannot read: {exc.__class__.__name__}") from None
    return Workspace.from_yaml(text, source=str(path), base_dir=path.absolute().parent)


def save_workspace(workspace: Workspace, path: str | os.PathLike) -> None:
    """Write ``workspace`` as YAML, atomically; a motion file is referred to relative to ``path``."""
    atomic_write_text(path, workspace.to_yaml(relative_to=Path(path).absolute().parent))
