"""Tools on the flange: a gripper, a sensor plate, a vacuum cup as collision shapes in tool0's frame.

A :class:`Tool` is a value: its shapes (spheres, capsules, boxes, cylinders; centres [m] and
``rpy`` [rad] in the frame of the robot's last link, ``tool0``) and its TCP, the pose of the
point the tool works at in that frame. :meth:`Tool.capsules` gives what both collision
backends test: spheres and capsules as they are, each box and cylinder covered by capsules
(:func:`cover_box`), since the exact checker's moving shapes are capsules; pybullet gets the
same capsules, so the two backends answer the same question.

A workspace names its tool (``tool:`` of ``kgp-workspace/4``: a shipped name, a tool file, or
the tool's mapping inline); the file format, ``kgp-tool/1``, is described in docs/formats.md,
the shipped tools and their sources in docs/robot.md.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from kgp.errors import WorkspaceError, shown
from kgp.files.formats import TOOL_FORMAT, TOOL_KEYS, TOOL_SHAPE_KEYS
from kgp.files.yaml_reader import load_yaml, read_yaml_text
from kgp.world.obstacles import MAX_ANGLE_RAD, SIZE_RANGE_M, check_name, three_numbers
from kgp.world.rotations import matrix_rpy, rpy_matrix

#: Most shapes a tool may hold.
MAX_TOOL_SHAPES = 32
#: Every point of a tool lies within this distance [m] of the flange.
MAX_TOOL_REACH_M = 1.0
#: A covering capsule's cross-section strips are at most this share of the box's smallest half extent wide.
STRIP_SHARE = 1.0
#: A flat cylinder's strips are at most this share of its half thickness wide (:func:`cover_disc`).
DISC_SHARE = 1.0


def shipped_tools() -> dict[str, Path]:
    """Shipped tool name -> its file (``kgp/assets/tools/<name>.yaml``)."""
    folder = Path(str(resources.files("kgp") / "assets" / "tools"))
    return {path.stem: path for path in sorted(folder.glob("*.yaml"))}


@dataclass(frozen=True)
class ToolShape:
    """One primitive of a tool, in tool0's frame.

    Attributes:
        shape: ``sphere``, ``capsule``, ``box`` or ``cylinder``.
        center: [m] (3,) (a capsule: the middle of its axis).
        radius: [m] (sphere, capsule, cylinder); size: full extents [m] (box).
        length: [m] a cylinder's height, a capsule's axis (between its sphere centres), along the local z.
        rpy: the shape's orientation [rad] (its local z: a cylinder's and a capsule's axis).
    """

    shape: str
    center: tuple[float, float, float]
    radius: float = 0.0
    length: float = 0.0
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.shape not in TOOL_SHAPE_KEYS:
            raise WorkspaceError(f"a tool shape must be one of {', '.join(TOOL_SHAPE_KEYS)}, got {shown(self.shape)}")
        object.__setattr__(self, "center", tuple(map(float, three_numbers(self.center, f"tool {self.shape} center"))))
        rpy = tuple(map(float, three_numbers(self.rpy, f"tool {self.shape} rpy")))
        if max(abs(v) for v in rpy) > MAX_ANGLE_RAD:
            raise WorkspaceError(f"tool {self.shape} rpy must be 3 angles in [-{MAX_ANGLE_RAD:g}, {MAX_ANGLE_RAD:g}] rad")
        object.__setattr__(self, "rpy", rpy)
        lo, hi = SIZE_RANGE_M
        sizes = {"sphere": ("radius",), "capsule": ("radius",), "cylinder": ("radius", "length"), "box": ()}[self.shape]
        for name in sizes:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise WorkspaceError(f"tool {self.shape} {name} must be a number in [{lo:g}, {hi:g}] m, got {shown(value)}")
            object.__setattr__(self, name, float(value))
        if self.shape == "capsule":
            length = self.length
            if isinstance(length, bool) or not isinstance(length, (int, float)) or not 0 <= length <= hi:
                raise WorkspaceError(f"tool capsule length must be a number in [0, {hi:g}] m, got {shown(length)}")
            object.__setattr__(self, "length", float(length))
        if self.shape == "box":
            size = three_numbers(self.size, "tool box size")
            if not all(lo <= v <= hi for v in size):
                raise WorkspaceError(f"tool box size must be 3 numbers in [{lo:g}, {hi:g}] m, got {shown(list(size))}")
            object.__setattr__(self, "size", tuple(map(float, size)))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"shape": self.shape, "center": list(self.center)}
        if self.shape == "box":
            out["size"] = list(self.size)
        else:
            out["radius"] = self.radius
        if self.shape in ("cylinder", "capsule"):
            out["length"] = self.length
        if self.shape != "sphere":
            out["rpy"] = list(self.rpy)
        return out

    def capsules(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """(p0 (3,), p1 (3,), radius [m]) in tool0's frame: capsules whose union holds this shape."""
        centre, rotation = np.asarray(self.center), rpy_matrix(self.rpy)
        if self.shape == "sphere":
            return [(centre.copy(), centre.copy(), self.radius)]
        if self.shape == "capsule":
            half = rotation[:, 2] * self.length / 2
            return [(centre - half, centre + half, self.radius)]
        if self.shape == "cylinder" and self.length / 2 >= self.radius:
            # a long cylinder: one capsule along its axis, its ends' spheres reaching the rims
            return cover_box_along(centre, rotation, self.radius, self.length / 2, axial=True)
        if self.shape == "cylinder":
            return cover_disc(centre, rotation, self.radius, self.length / 2)
        return cover_box(centre, rotation, np.asarray(self.size) / 2)


def cover_box_along(centre: np.ndarray, rotation: np.ndarray, cross: float, half_length: float,
                    axial: bool = False) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """One capsule along the local z of ``rotation`` holding a cross-section of half-diagonal ``cross`` [m]
    (``axial``: a disc of that radius) over ``+-half_length`` [m]: radius ``R = sqrt(cross^2 + d^2)``, axis
    ``+-(half_length - d)``, ``d = cross / 2``, so the ends' spheres hold the rims."""
    d = cross / 2
    radius = math.hypot(cross, d)
    half = rotation[:, 2] * max(half_length - d, 0.0)
    return [(centre - half, centre + half, radius)]


def cover_box(centre: np.ndarray, rotation: np.ndarray, half: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules whose union holds the box of half extents ``half`` [m] (3,) at ``centre`` turned by ``rotation``.

    The capsules lie along the box's longest axis C. Its cross-section (smallest half extent ``a``, middle ``b``)
    is cut into ``n = ceil(b / (STRIP_SHARE a))`` strips along the middle axis; each strip's capsule holds it
    (:func:`cover_box_along`). The cover reaches at most ``~0.6 a`` past a face across the strips and ``~0.9 a``
    past the ends along C (docs/robot.md, "Tools")."""
    order = np.argsort(half, kind="stable")  # smallest, middle, longest
    a, b, c = (float(half[k]) for k in order)
    axes = rotation[:, order]
    strips = max(1, math.ceil(b / (STRIP_SHARE * a) - 1e-9))
    width = b / strips
    cross = math.hypot(a, width)
    out = []
    for k in range(strips):
        offset = -b + width * (2 * k + 1)
        out += cover_box_along(centre + axes[:, 1] * offset, axes, cross, c)
    return out


def cover_disc(centre: np.ndarray, rotation: np.ndarray, radius: float, half: float) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules holding a flat cylinder (a disc: ``half`` [m] thickness either side of its mid-plane, under its
    ``radius`` [m]): chords along its local x, one per strip of the local y at most ``half`` wide, each as long
    as the disc is at the strip's inner edge (:func:`cover_box_along` then holds the strip's rim)."""
    strips = max(1, math.ceil(2 * radius / (DISC_SHARE * half) - 1e-9))
    width = radius / strips  # half the strip's width
    cross = math.hypot(half, width)
    out = []
    for k in range(strips):
        lo, hi = -radius + 2 * width * k, -radius + 2 * width * (k + 1)
        inner = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))
        chord = math.sqrt(max(radius * radius - inner * inner, 0.0))
        turned = rotation[:, [1, 2, 0]]  # the capsule's axis (its local z) along the disc's x
        out += cover_box_along(centre + rotation[:, 1] * (lo + width), turned, cross, chord)
    return out


@dataclass(frozen=True)
class Tool:
    """A tool bolted to the flange.

    Attributes:
        name: its name (a shipped tool's is its file's stem).
        shapes: its primitives in tool0's frame.
        tcp: the TCP's position [m] (3,) and ``tcp_rpy`` [rad] in tool0's frame: where pose goals put it.
        source: where it was read: a shipped name, a tool file's absolute path, or "" (given inline).
    """

    name: str
    shapes: tuple[ToolShape, ...]
    tcp: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tcp_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        check_name(self.name, "the tool name")
        object.__setattr__(self, "shapes", tuple(self.shapes))
        if not 1 <= len(self.shapes) <= MAX_TOOL_SHAPES or not all(isinstance(s, ToolShape) for s in self.shapes):
            raise WorkspaceError(f"a tool has 1 to {MAX_TOOL_SHAPES} shapes (ToolShape values), got {len(self.shapes)}")
        object.__setattr__(self, "tcp", tuple(map(float, three_numbers(self.tcp, "tool tcp"))))
        object.__setattr__(self, "tcp_rpy", tuple(map(float, three_numbers(self.tcp_rpy, "tool tcp_rpy"))))
        reach = max(float(np.linalg.norm(p)) + r for p0, p1, r in self.capsules() for p in (p0, p1))
        if reach > MAX_TOOL_REACH_M or float(np.linalg.norm(self.tcp)) > MAX_TOOL_REACH_M:
            raise WorkspaceError(f"tool {self.name!r} reaches {reach:.3f} m from the flange; at most {MAX_TOOL_REACH_M:g} m")

    def capsules(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """Every shape's capsules (:meth:`ToolShape.capsules`), in shape order: what the checkers test."""
        return [capsule for shape in self.shapes for capsule in shape.capsules()]

    def tcp_matrix(self) -> np.ndarray:
        """The TCP in tool0's frame, (4, 4)."""
        out = np.eye(4)
        out[:3, :3] = rpy_matrix(self.tcp_rpy)
        out[:3, 3] = self.tcp
        return out

    def to_dict(self) -> dict[str, Any]:
        """The tool file's mapping (``format`` first)."""
        return {"format": TOOL_FORMAT, "name": self.name, "tcp": list(self.tcp), "tcp_rpy": list(self.tcp_rpy),
                "shapes": [shape.to_dict() for shape in self.shapes]}

    @classmethod
    def from_dict(cls, data: Any, source: str = "") -> Tool:
        """A tool from its mapping (a tool file's, or a workspace's inline ``tool:``, where ``format`` may be left out)."""
        if not isinstance(data, dict):
            raise WorkspaceError(f"a tool must be a mapping with keys {', '.join(TOOL_KEYS)}")
        unknown = sorted(set(data) - set(TOOL_KEYS), key=str)
        if unknown:
            raise WorkspaceError(f"tool: unknown key(s) {', '.join(map(str, unknown[:8]))}; allowed: {', '.join(TOOL_KEYS)}")
        if data.get("format", TOOL_FORMAT) != TOOL_FORMAT:
            raise WorkspaceError(f"tool: format must be {TOOL_FORMAT!r}, got {shown(data.get('format'))}")
        raw = data.get("shapes")
        if not isinstance(raw, list) or len(raw) > MAX_TOOL_SHAPES:
            raise WorkspaceError(f"tool: shapes must be a list of 1 to {MAX_TOOL_SHAPES} shapes")
        shapes = []
        for index, entry in enumerate(raw):
            if not isinstance(entry, dict) or entry.get("shape") not in TOOL_SHAPE_KEYS:
                raise WorkspaceError(f"tool shapes[{index}]: a mapping whose shape is one of {', '.join(TOOL_SHAPE_KEYS)}")
            allowed = TOOL_SHAPE_KEYS[entry["shape"]]
            extra = sorted(set(entry) - set(allowed), key=str)
            if extra or "center" not in entry:
                raise WorkspaceError(f"tool shapes[{index}] ({entry['shape']}): keys {', '.join(allowed)} (center required)")
            try:
                shapes.append(ToolShape(**entry))
            except (WorkspaceError, TypeError) as exc:
                raise WorkspaceError(f"tool shapes[{index}]: {exc}") from None
        name = data.get("name", Path(source).stem if source else "tool")
        return cls(name, tuple(shapes), data.get("tcp", (0.0, 0.0, 0.0)), data.get("tcp_rpy", (0.0, 0.0, 0.0)), source)


@lru_cache(maxsize=64)
def _read_tool(path: str) -> Tool:
    data = load_yaml(read_yaml_text(Path(path), "tool", WorkspaceError), path, WorkspaceError)
    if not isinstance(data, dict) or data.get("format") != TOOL_FORMAT:
        raise WorkspaceError(f"{path}: not a tool file (format {TOOL_FORMAT!r})")
    try:
        return Tool.from_dict(data, path)
    except WorkspaceError as exc:
        raise WorkspaceError(f"{path}: {exc}") from None


def get_tool(name: Any, relative_to: str | os.PathLike | None = None) -> Tool:
    """The tool ``name`` names: a shipped one (:func:`shipped_tools`), or a tool file (``.yaml``/``.yml``;
    relative to ``relative_to`` where given); WorkspaceError (one line) otherwise."""
    shipped = shipped_tools()
    if isinstance(name, str) and name in shipped:
        tool = _read_tool(str(shipped[name]))
        return Tool(tool.name, tool.shapes, tool.tcp, tool.tcp_rpy, name)
    if not isinstance(name, str) or not name.lower().endswith((".yaml", ".yml")):
        raise WorkspaceError(f"unknown tool {shown(name)}; allowed: {', '.join(shipped)} or the path of a tool file (.yaml)")
    path = (Path(name) if relative_to is None else Path(relative_to) / name).expanduser().resolve()
    if not path.is_file():
        raise WorkspaceError(f"tool file {str(path)!r} is not a file")
    return _read_tool(str(path))


def flange_pose(pose: np.ndarray, tool: Tool | None) -> np.ndarray:
    """The flange (tool0) pose (4, 4) that puts ``tool``'s TCP at ``pose`` (4, 4); ``pose`` itself without a tool."""
    if tool is None:
        return np.asarray(pose, dtype=float)
    return np.asarray(pose, dtype=float) @ np.linalg.inv(tool.tcp_matrix())


def capsule_origin(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, tuple[float, float, float], float]:
    """A capsule from ``p0`` to ``p1`` as URDF writes it: (origin xyz, rpy turning z onto the axis, length)."""
    axis = np.asarray(p1, dtype=float) - p0
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return (np.asarray(p0) + p1) / 2, matrix_rpy(np.column_stack([x, np.cross(z, x), z])), length
