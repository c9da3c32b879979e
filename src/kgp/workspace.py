"""Workspaces: the robot's base, a set of named box obstacles and, optionally, a
human worker's arm, stored as YAML.

A workspace is a value (a frozen dataclass), validated where it enters the
program; every error names the file, the field and what is allowed.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from kgp._io import atomic_write_text
from kgp._yaml import MAX_YAML_BYTES, NoAliasDumper, load_yaml
from kgp.errors import KgpError, WorkspaceError, shown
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
from kgp.arm import HumanArm
from kgp.robot import get_robot
from kgp.rotations import rpy_matrix  # noqa: F401 - also kgp.workspace.rpy_matrix, as before

#: Limits of what a workspace may hold (docs/formats.md, "Limits"). The collision
#: checker represents every value inside them exactly enough; past them a file is
#: refused at load time, never silently changed: pybullet drops a box it cannot
#: represent (a 1e308 m wall vanished and a plan through it came back "solved").
MAX_OBSTACLES = 256
#: Box sizes [m], each of the 3: [min, max].
SIZE_RANGE_M = (0.001, 100.0)
#: Largest |coordinate| of a box centre, the robot base or the worker's shoulder [m].
MAX_COORDINATE_M = 100.0
#: Largest |angle| of a box's roll, pitch, yaw [rad].
MAX_ANGLE_RAD = 10.0
#: Workspace and box names: letters, digits, ``_``, ``.``, ``-``; not starting with ``.`` or ``-``;
#: 1 to 64 characters. Names become HDF5 group names and parts of file names.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,63}")
NAME_RULE = "1-64 characters from A-Z a-z 0-9 _ . -, not starting with . or -"


def check_name(name, what: str) -> str:
    """``name`` if it follows :data:`NAME_RULE`, else WorkspaceError naming ``what``."""
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise WorkspaceError(f"{what} must be {NAME_RULE}; got {shown(name)}")
    return name


#: Corner signs in a fixed order, so the graph's obstacle nodes are stable.
_CORNER_SIGNS = np.array(
    [[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)]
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
        check_name(self.name, "an obstacle name")
        limits = (
            ("center", self.center, -MAX_COORDINATE_M, MAX_COORDINATE_M, "numbers", "m"),
            ("size", self.size, SIZE_RANGE_M[0], SIZE_RANGE_M[1], "positive numbers", "m"),
            ("rpy", self.rpy, -MAX_ANGLE_RAD, MAX_ANGLE_RAD, "angles", "rad"),
        )
        for label, value, lo, hi, kind, unit in limits:
            values = _three_numbers(value, f"obstacle {self.name!r}: {label}")
            if not all(lo <= v <= hi for v in values):
                raise WorkspaceError(f"obstacle {self.name!r}: {label} must be 3 {kind} in [{lo:g}, {hi:g}] {unit}, got {shown(list(values))}")
            object.__setattr__(self, label, values)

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
        robot: a shipped robot's name (``ur5e``, ``ur5``) or a URDF's path (:func:`kgp.robot.get_robot`;
            kept absolute, written relative to the YAML file's folder).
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
        check_name(self.name, "the workspace name")
        if self.human is not None and not isinstance(self.human, HumanArm):
            raise WorkspaceError(f"human must be a HumanArm value or None, got {type(self.human).__name__}")
        try:
            robot = get_robot(self.robot)
        except KgpError as exc:  # a refused URDF: the line that says what is supported
            raise WorkspaceError(f"robot: {exc}") from None
        object.__setattr__(self, "robot", robot.name)
        base = _three_numbers(self.base, "base")
        points = [("base", base)] + ([("human.shoulder", self.human.shoulder)] if self.human is not None else [])
        for label, point in points:
            if max(abs(v) for v in point) > MAX_COORDINATE_M:
                raise WorkspaceError(f"{label} must be 3 numbers in [-{MAX_COORDINATE_M:g}, {MAX_COORDINATE_M:g}] m, got {shown(list(point))}")
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        if len(self.obstacles) > MAX_OBSTACLES:
            raise WorkspaceError(f"{len(self.obstacles)} obstacles; a workspace holds at most {MAX_OBSTACLES}, so that checks and time limits stay bounded")
        seen: set[str] = set()
        for box in self.obstacles:
            if not isinstance(box, Box):
                raise WorkspaceError(f"obstacles must be Box values, got {type(box).__name__}")
            if box.name in seen:
                raise WorkspaceError(f"obstacle name {box.name!r} is used twice; names must be unique")
            seen.add(box.name)
        shape = robot.base_shape
        # a robot read from a URDF has no named base cylinder: its base link's origin stands for it
        heights = [0.0] if shape is None else np.linspace(shape.z0 + 0.005, shape.z1, 10)
        axis = np.array([[0.0, 0.0, z] for z in heights])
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
            "robot": self.robot if relative_to is None or not os.path.isabs(self.robot)
            else Path(os.path.relpath(self.robot, relative_to)).as_posix(),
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
        return yaml.dump(self.to_dict(relative_to), Dumper=NoAliasDumper, sort_keys=False, default_flow_style=None)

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
        data = load_yaml(text, source, WorkspaceError)  # no aliases, no duplicate keys, bounded size
        return cls.from_dict(data, source, base_dir)


def _keys(keys) -> str:
    """Unknown keys as the message lists them: at most 80 characters, whatever the file holds."""
    text = ", ".join(str(k)[:40] for k in list(keys)[:8])
    return text if len(text) <= 80 else text[:77] + "..."


def _three_numbers(value: Any, label: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise WorkspaceError(f"{label} must be a list of 3 numbers, got {shown(value)}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise WorkspaceError(f"{label} must be a list of 3 numbers, got {shown(value)}")
        try:
            number = float(v)
        except OverflowError:  # an integer too large for a float
            number = math.inf
        if not math.isfinite(number):
            raise WorkspaceError(f"{label} must be finite numbers, got {shown(value)}")
        out.append(number)
    return (out[0], out[1], out[2])


def _from_dict(data: Any, base_dir: str | os.PathLike | None = None) -> Workspace:
    if not isinstance(data, dict):
        raise WorkspaceError("a workspace file must be a YAML mapping with keys " + ", ".join(WORKSPACE_KEYS))
    version2 = data.get("format") == WORKSPACE_FORMAT_V2
    if "human" in data and data.get("format") == WORKSPACE_FORMAT:
        raise WorkspaceError(f"the human section needs format {WORKSPACE_FORMAT_V2!r}; this file says {WORKSPACE_FORMAT!r}")
    if data.get("format") not in (WORKSPACE_FORMAT, WORKSPACE_FORMAT_V2):
        raise WorkspaceError(f"format must be {WORKSPACE_FORMAT!r} or {WORKSPACE_FORMAT_V2!r}, got {shown(data.get('format'))}")
    keys = WORKSPACE_KEYS_V2 if version2 else WORKSPACE_KEYS
    unknown = sorted(set(data) - set(keys))
    if unknown:
        raise WorkspaceError(f"unknown key(s) {_keys(unknown)}; allowed: {', '.join(keys)}")
    for key in ("name",):
        if key not in data:
            raise WorkspaceError(f"missing key {key!r}")
    obstacles_raw = data.get("obstacles", [])
    if obstacles_raw is None:
        obstacles_raw = []
    if not isinstance(obstacles_raw, list):
        raise WorkspaceError("obstacles must be a list of boxes")
    if len(obstacles_raw) > MAX_OBSTACLES:  # refused before building thousands of boxes
        raise WorkspaceError(f"{len(obstacles_raw)} obstacles; a workspace holds at most {MAX_OBSTACLES}, so that checks and time limits stay bounded")
    boxes = []
    for index, raw in enumerate(obstacles_raw):
        label = f"obstacles[{index}]"
        if not isinstance(raw, dict):
            raise WorkspaceError(f"{label} must be a mapping with keys {', '.join(BOX_KEYS)}")
        unknown = sorted(set(raw) - set(BOX_KEYS))
        if unknown:
            raise WorkspaceError(f"{label}: unknown key(s) {_keys(unknown)}; allowed: {', '.join(BOX_KEYS)}")
        missing = [k for k in BOX_REQUIRED if k not in raw]
        if missing:
            raise WorkspaceError(f"{label}: missing key(s) {', '.join(missing)}")
        try:
            boxes.append(Box(name=raw["name"], center=raw["center"], size=raw["size"], rpy=raw.get("rpy", (0.0, 0.0, 0.0))))
        except WorkspaceError as exc:
            raise WorkspaceError(f"{label}: {exc}") from None
    human = _human_from_dict(data["human"], base_dir) if data.get("human") is not None else None
    name = data["name"]
    if isinstance(name, (int, float)) and not isinstance(name, bool):
        name = str(name)  # `name: 7` means the name "7"; a list or mapping is refused by the name rule
    return Workspace(
        name=name if name is not None else "",
        robot=_robot_path(data.get("robot", "ur5e"), base_dir),
        base=data.get("base", (0.0, 0.0, 0.0)),
        obstacles=tuple(boxes),
        human=human,
    )


def _robot_path(robot: Any, base_dir: str | os.PathLike | None) -> Any:
    """A relative URDF path in a workspace file is relative to the file's folder."""
    if isinstance(robot, str) and robot.lower().endswith(".urdf") and base_dir is not None and not os.path.isabs(robot):
        return str(Path(base_dir) / robot)
    return robot


def _human_from_dict(raw: Any, base_dir: str | os.PathLike | None) -> HumanArm:
    if not isinstance(raw, dict):
        raise WorkspaceError(f"human must be a mapping with keys {', '.join(HUMAN_KEYS)}")
    unknown = sorted(set(raw) - set(HUMAN_KEYS))
    if unknown:
        raise WorkspaceError(f"human: unknown key(s) {_keys(unknown)}; allowed: {', '.join(HUMAN_KEYS)}")
    missing = [k for k in HUMAN_REQUIRED if k not in raw]
    if missing:
        raise WorkspaceError(f"human: missing key(s) {', '.join(missing)}")
    motion = raw.get("motion")
    if motion is not None:
        if not isinstance(motion, str) or not motion:
            raise WorkspaceError(f"human.motion must be a path to a motion CSV (relative to this file), got {shown(motion)}")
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
        if path.is_file() and path.stat().st_size > MAX_YAML_BYTES:  # not read into memory at all
            raise WorkspaceError(f"{path}: {path.stat().st_size} bytes; a workspace file holds at most {MAX_YAML_BYTES}")
        text = path.read_text()
    except FileNotFoundError:
        raise WorkspaceError(f"{path}: no such workspace file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise WorkspaceError(f"{path}: cannot read: {exc.__class__.__name__}") from None
    return Workspace.from_yaml(text, source=str(path), base_dir=path.absolute().parent)


def save_workspace(workspace: Workspace, path: str | os.PathLike) -> None:
    """Write ``workspace`` as YAML, atomically; a motion file is referred to relative to ``path``."""
    atomic_write_text(path, workspace.to_yaml(relative_to=Path(path).absolute().parent))
