"""Workspaces: the robot's base, a set of named obstacles (boxes, cylinders, spheres) and,
optionally, a human worker's arm, stored as YAML.

A workspace is a value (a frozen dataclass), validated where it enters the
program; every error names the file, the field and what is allowed.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Union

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
    OBSTACLE_SHAPES,
    SHAPE_KEYS,
    SHAPE_REQUIRED,
    WORKSPACE_FORMAT_V2,
    WORKSPACE_FORMAT_V3,
    WORKSPACE_KEYS,
    WORKSPACE_KEYS_V2,
    WORKSPACE_KEYS_V3,
)
from kgp.arm import HumanArm
from kgp.robot import get_robot
from kgp.rotations import rpy_matrix  # noqa: F401 - also kgp.workspace.rpy_matrix, as before

#: Limits of what a workspace may hold (docs/formats.md, "Limits"). The collision
#: checker represents every value inside them exactly enough; past them a file is
#: refused at load time, never silently changed: pybullet drops a box it cannot
#: represent (a 1e308 m wall vanished and a plan through it came back "solved").
MAX_OBSTACLES = 256
#: Box sizes, cylinder and sphere radii, cylinder lengths [m]: [min, max].
SIZE_RANGE_M = (0.001, 100.0)
#: Largest |coordinate| of an obstacle's centre, the robot base or the worker's shoulder [m].
MAX_COORDINATE_M = 100.0
#: Largest |angle| of an obstacle's roll, pitch, yaw [rad].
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


def _check_pose(obstacle, with_rpy: bool = True) -> None:
    """Validate and normalise ``center`` (and ``rpy``) of ``obstacle`` in place (a frozen dataclass)."""
    limits = [("center", obstacle.center, -MAX_COORDINATE_M, MAX_COORDINATE_M, "numbers", "m")]
    if with_rpy:
        limits.append(("rpy", obstacle.rpy, -MAX_ANGLE_RAD, MAX_ANGLE_RAD, "angles", "rad"))
    for label, value, lo, hi, kind, unit in limits:
        values = _three_numbers(value, f"obstacle {obstacle.name!r}: {label}")
        if not all(lo <= v <= hi for v in values):
            raise WorkspaceError(f"obstacle {obstacle.name!r}: {label} must be 3 {kind} in [{lo:g}, {hi:g}] {unit}, got {shown(list(values))}")
        object.__setattr__(obstacle, label, values)


def _check_length(obstacle, label: str) -> None:
    """Validate the positive length ``label`` (a radius or a length [m]) of ``obstacle`` in place."""
    value = getattr(obstacle, label)
    lo, hi = SIZE_RANGE_M
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise WorkspaceError(f"obstacle {obstacle.name!r}: {label} must be a number in [{lo:g}, {hi:g}] m, got {shown(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not (lo <= number <= hi):  # NaN fails too
        raise WorkspaceError(f"obstacle {obstacle.name!r}: {label} must be a number in [{lo:g}, {hi:g}] m, got {shown(value)}")
    object.__setattr__(obstacle, label, number)


def _box_corners(center, rotation, half) -> np.ndarray:
    return np.asarray(center) + (_CORNER_SIGNS * np.asarray(half)) @ rotation.T


@dataclass(frozen=True)
class Box:
    """A box obstacle.

    Attributes:
        name: unique within its workspace.
        center: box centre in the world frame [m], (3,).
        size: full extents along the box's own x, y, z [m], (3,), all > 0.
        rpy: orientation as fixed-axis roll, pitch, yaw [rad], (3,).
    """

    shape: ClassVar[str] = "box"
    name: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        check_name(self.name, "an obstacle name")
        _check_pose(self)
        values = _three_numbers(self.size, f"obstacle {self.name!r}: size")
        lo, hi = SIZE_RANGE_M
        if not all(lo <= v <= hi for v in values):
            raise WorkspaceError(f"obstacle {self.name!r}: size must be 3 positive numbers in [{lo:g}, {hi:g}] m, got {shown(list(values))}")
        object.__setattr__(self, "size", values)

    @property
    def rotation(self) -> np.ndarray:
        """Box frame -> world rotation, (3, 3)."""
        return rpy_matrix(self.rpy)

    @property
    def half_extents(self) -> np.ndarray:
        """Half extents [m] (3,) along the box's own axes."""
        return np.asarray(self.size) / 2

    def corners(self) -> np.ndarray:
        """The 8 corners in the world frame [m], shape (8, 3), in a fixed order."""
        return _box_corners(self.center, self.rotation, self.half_extents)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point [m] (N, 3) lies inside the box (boundary excluded); (N,)."""
        local = (np.atleast_2d(points) - np.asarray(self.center)) @ self.rotation
        return np.all(np.abs(local) < np.asarray(self.size) / 2, axis=-1)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "center": list(self.center), "size": list(self.size)}
        if any(self.rpy):
            out["rpy"] = list(self.rpy)
        return out


#: What stands for a round obstacle in the graph (:meth:`Cylinder.corners`, :meth:`Sphere.corners`):
#: ``bounding``, the corners of its oriented bounding box (the network sees the box it fits in), or
#: ``inscribed``, the corners of the largest box of the same frame inside it (4 points on each rim of
#: a cylinder). docs/results.md ("Cylinders and spheres") measures both; the graph uses this one.
ROUND_CORNERS = "bounding"


@dataclass(frozen=True)
class Cylinder:
    """A solid cylinder obstacle (URDF's and MoveIt's convention).

    Attributes:
        name: unique within its workspace.
        center: the cylinder's centre in the world frame [m], (3,): midway along its axis.
        radius: [m], > 0.
        length: full height along the cylinder's own z axis [m], > 0.
        rpy: orientation as fixed-axis roll, pitch, yaw [rad], (3,); the axis is the rotated z.
    """

    shape: ClassVar[str] = "cylinder"
    name: str
    center: tuple[float, float, float]
    radius: float
    length: float
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        check_name(self.name, "an obstacle name")
        _check_pose(self)
        _check_length(self, "radius")
        _check_length(self, "length")

    @property
    def rotation(self) -> np.ndarray:
        """Cylinder frame -> world rotation, (3, 3); column 2 is the axis."""
        return rpy_matrix(self.rpy)

    @property
    def axis(self) -> np.ndarray:
        """Unit axis in the world frame, (3,)."""
        return self.rotation[:, 2]

    @property
    def half_extents(self) -> np.ndarray:
        """Half extents [m] (3,) of its bounding box in its own frame: radius, radius, half length."""
        return np.array([self.radius, self.radius, self.length / 2])

    def corners(self) -> np.ndarray:
        """8 points [m] (8, 3) that stand for it in the graph, in :meth:`Box.corners`' order
        (:data:`ROUND_CORNERS`: its bounding box's corners, or 4 points on each rim)."""
        half = self.half_extents
        if ROUND_CORNERS == "inscribed":
            half = half * np.array([math.sqrt(0.5), math.sqrt(0.5), 1.0])
        return _box_corners(self.center, self.rotation, half)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point [m] (N, 3) lies inside the cylinder (boundary excluded); (N,)."""
        local = (np.atleast_2d(points) - np.asarray(self.center)) @ self.rotation
        return (np.abs(local[:, 2]) < self.length / 2) & (np.hypot(local[:, 0], local[:, 1]) < self.radius)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "shape": "cylinder", "center": list(self.center),
                               "radius": self.radius, "length": self.length}
        if any(self.rpy):
            out["rpy"] = list(self.rpy)
        return out


@dataclass(frozen=True)
class Sphere:
    """A solid sphere obstacle.

    Attributes:
        name: unique within its workspace.
        center: the sphere's centre in the world frame [m], (3,).
        radius: [m], > 0.
    """

    shape: ClassVar[str] = "sphere"
    name: str
    center: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        check_name(self.name, "an obstacle name")
        _check_pose(self, with_rpy=False)
        _check_length(self, "radius")

    @property
    def rpy(self) -> tuple[float, float, float]:
        """A sphere has no orientation: (0, 0, 0)."""
        return (0.0, 0.0, 0.0)

    @property
    def rotation(self) -> np.ndarray:
        """The identity, (3, 3): the frame its corners are laid out in."""
        return np.eye(3)

    @property
    def half_extents(self) -> np.ndarray:
        """Half extents [m] (3,) of its bounding cube: the radius, 3 times."""
        return np.full(3, self.radius)

    def corners(self) -> np.ndarray:
        """8 points [m] (8, 3) that stand for it in the graph, in :meth:`Box.corners`' order
        (:data:`ROUND_CORNERS`: its bounding cube's corners, or those of the cube inside it)."""
        half = self.half_extents
        if ROUND_CORNERS == "inscribed":
            half = half / math.sqrt(3.0)
        return _box_corners(self.center, self.rotation, half)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point [m] (N, 3) lies inside the sphere (boundary excluded); (N,)."""
        return np.linalg.norm(np.atleast_2d(points) - np.asarray(self.center), axis=-1) < self.radius

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "shape": "sphere", "center": list(self.center), "radius": self.radius}


#: Any obstacle of a workspace.
Obstacle = Union[Box, Cylinder, Sphere]
SHAPES = {"box": Box, "cylinder": Cylinder, "sphere": Sphere}


@dataclass(frozen=True)
class Workspace:
    """A robot cell: the robot, where its base stands, and the obstacles.

    Attributes:
        name: identifier, stored in datasets and reports.
        robot: a shipped robot's name (``ur5e``, ``ur5``) or a URDF's path (:func:`kgp.robot.get_robot`;
            kept absolute, written relative to the YAML file's folder).
        base: robot base position in the world frame [m], (3,).
        obstacles: the boxes, cylinders and spheres, names unique.
        human: the worker's arm, or None (written as format /1 without a human and without round
            obstacles, /2 with a human and only boxes, /3 with any cylinder or sphere).
    """

    name: str
    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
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
            if not isinstance(box, (Box, Cylinder, Sphere)):
                raise WorkspaceError(f"obstacles must be Box, Cylinder or Sphere values, got {type(box).__name__}")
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
                    "the base may rest on an obstacle but not sit inside one"
                )

    @property
    def format(self) -> str:
        """The oldest format that holds this workspace: /3 with a cylinder or sphere, else /2 with a human, else /1."""
        if any(obstacle.shape != "box" for obstacle in self.obstacles):
            return WORKSPACE_FORMAT_V3
        return WORKSPACE_FORMAT if self.human is None else WORKSPACE_FORMAT_V2

    def corners(self) -> np.ndarray:
        """The 8 points that stand for every obstacle [m], shape (K, 8, 3), in obstacle order
        (a box's corners; :meth:`Cylinder.corners`, :meth:`Sphere.corners`)."""
        if not self.obstacles:
            return np.zeros((0, 8, 3))
        return np.stack([box.corners() for box in self.obstacles])

    def to_dict(self, relative_to: str | os.PathLike | None = None) -> dict[str, Any]:
        """The YAML mapping; an absolute ``human.motion`` is written relative to ``relative_to`` (a folder)."""
        out: dict[str, Any] = {
            "format": self.format,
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
    version = data.get("format")
    if "human" in data and version == WORKSPACE_FORMAT:
        raise WorkspaceError(f"the human section needs format {WORKSPACE_FORMAT_V2!r}; this file says {WORKSPACE_FORMAT!r}")
    if version not in (WORKSPACE_FORMAT, WORKSPACE_FORMAT_V2, WORKSPACE_FORMAT_V3):
        raise WorkspaceError(f"format must be {WORKSPACE_FORMAT!r} or {WORKSPACE_FORMAT_V2!r} (or {WORKSPACE_FORMAT_V3!r}, "
                             f"which adds cylinders and spheres), got {shown(version)}")
    keys = {WORKSPACE_FORMAT: WORKSPACE_KEYS, WORKSPACE_FORMAT_V2: WORKSPACE_KEYS_V2}.get(version, WORKSPACE_KEYS_V3)
    unknown = sorted(set(data) - set(keys), key=str)
    if unknown:
        raise WorkspaceError(f"unknown key(s) {_keys(unknown)}; allowed: {', '.join(keys)}")
    for key in ("name",):
        if key not in data:
            raise WorkspaceError(f"missing key {key!r}")
    obstacles_raw = data.get("obstacles", [])
    if obstacles_raw is None:
        obstacles_raw = []
    if not isinstance(obstacles_raw, list):
        raise WorkspaceError("obstacles must be a list of " + ("boxes" if version != WORKSPACE_FORMAT_V3 else "boxes, cylinders and spheres"))
    if len(obstacles_raw) > MAX_OBSTACLES:  # refused before building thousands of boxes
        raise WorkspaceError(f"{len(obstacles_raw)} obstacles; a workspace holds at most {MAX_OBSTACLES}, so that checks and time limits stay bounded")
    boxes = [_obstacle_from_dict(raw, f"obstacles[{index}]", version == WORKSPACE_FORMAT_V3)
             for index, raw in enumerate(obstacles_raw)]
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


def _obstacle_from_dict(raw: Any, label: str, shapes: bool) -> Obstacle:
    """One entry of ``obstacles``; ``shapes``: the file is /3, where ``shape`` may name a cylinder or sphere."""
    if not shapes:
        if not isinstance(raw, dict):
            raise WorkspaceError(f"{label} must be a mapping with keys {', '.join(BOX_KEYS)}")
        unknown = sorted(set(raw) - set(BOX_KEYS), key=str)
        if unknown:
            hint = f" (cylinders and spheres need format {WORKSPACE_FORMAT_V3!r})" if "shape" in unknown else ""
            raise WorkspaceError(f"{label}: unknown key(s) {_keys(unknown)}; allowed: {', '.join(BOX_KEYS)}{hint}")
        shape = "box"
    else:
        if not isinstance(raw, dict):
            raise WorkspaceError(f"{label} must be a mapping with keys name, shape ({' | '.join(OBSTACLE_SHAPES)}), center, ...")
        shape = raw.get("shape", "box")
        if shape not in OBSTACLE_SHAPES:
            raise WorkspaceError(f"{label}: shape must be one of {', '.join(OBSTACLE_SHAPES)}, got {shown(shape)}")
    allowed = BOX_KEYS if not shapes else SHAPE_KEYS[shape]
    unknown = sorted(set(raw) - set(allowed), key=str)
    if unknown:
        raise WorkspaceError(f"{label}: unknown key(s) {_keys(unknown)} for a {shape}; allowed: {', '.join(allowed)}")
    missing = [k for k in (BOX_REQUIRED if not shapes else SHAPE_REQUIRED[shape]) if k not in raw]
    if missing:
        raise WorkspaceError(f"{label}: missing key(s) {', '.join(missing)}")
    fields = {k: v for k, v in raw.items() if k != "shape"}
    try:
        return SHAPES[shape](**fields)
    except WorkspaceError as exc:
        raise WorkspaceError(f"{label}: {exc}") from None


def _robot_path(robot: Any, base_dir: str | os.PathLike | None) -> Any:
    """A relative URDF path in a workspace file is relative to the file's folder."""
    if isinstance(robot, str) and robot.lower().endswith(".urdf") and base_dir is not None and not os.path.isabs(robot):
        return str(Path(base_dir) / robot)
    return robot


def _human_from_dict(raw: Any, base_dir: str | os.PathLike | None) -> HumanArm:
    if not isinstance(raw, dict):
        raise WorkspaceError(f"human must be a mapping with keys {', '.join(HUMAN_KEYS)}")
    unknown = sorted(set(raw) - set(HUMAN_KEYS), key=str)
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
