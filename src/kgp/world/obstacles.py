"""Obstacle values: boxes, cylinders and spheres, validated where they are built.

Each is a frozen dataclass with its pose, ``rotation``, ``half_extents``, ``contains``,
``corners`` (the 8 points that stand for it in the graph) and ``to_dict`` (its YAML
entry); the limits every value must keep are here too (docs/formats.md, "Limits").
:mod:`kgp.world.workspace` holds them in a :class:`~kgp.world.workspace.Workspace`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from kgp.errors import WorkspaceError, shown
from kgp.files.numbers import as_number
from kgp.world.rotations import rpy_matrix

#: Limits of what a workspace may hold (docs/formats.md, "Limits"). The collision
#: checker represents every value inside them exactly enough; past them a file is
#: refused at load time, never silently changed: pybullet drops a box it cannot
#: represent (a 1e308 m wall vanished and a plan through it came back "solved").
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
        values = three_numbers(value, f"obstacle {obstacle.name!r}: {label}")
        if not all(lo <= v <= hi for v in values):
            raise WorkspaceError(f"obstacle {obstacle.name!r}: {label} must be 3 {kind} in [{lo:g}, {hi:g}] {unit}, got {shown(list(values))}")
        object.__setattr__(obstacle, label, values)


def _check_length(obstacle, label: str) -> None:
    """Validate the positive length ``label`` (a radius or a length [m]) of ``obstacle`` in place."""
    value = getattr(obstacle, label)
    lo, hi = SIZE_RANGE_M
    number = as_number(value)
    if number is None or not (lo <= number <= hi):  # NaN fails too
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
        values = three_numbers(self.size, f"obstacle {self.name!r}: size")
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
Obstacle = Box | Cylinder | Sphere
SHAPES = {"box": Box, "cylinder": Cylinder, "sphere": Sphere}


def three_numbers(value: Any, label: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise WorkspaceError(f"{label} must be a list of 3 numbers, got {shown(value)}")
    out = []
    for v in value:
        number = as_number(v)
        if number is None:
            raise WorkspaceError(f"{label} must be a list of 3 numbers, got {shown(value)}")
        if not math.isfinite(number):
            raise WorkspaceError(f"{label} must be finite numbers, got {shown(value)}")
        out.append(number)
    return (out[0], out[1], out[2])
