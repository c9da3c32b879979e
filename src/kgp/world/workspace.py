"""Workspaces: the robot's base, a set of named obstacles (boxes, cylinders, spheres) and,
optionally, a human worker's arm, stored as YAML.

A workspace is a value (a frozen dataclass), validated where it enters the
program; every error names the file, the field and what is allowed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from kgp.errors import KgpError, WorkspaceError, shown
from kgp.files.atomic import atomic_write_text
from kgp.files.formats import (
    BOX_KEYS,
    BOX_REQUIRED,
    HUMAN_KEYS,
    HUMAN_REQUIRED,
    OBSTACLE_SHAPES,
    SHAPE_KEYS,
    SHAPE_REQUIRED,
    WORKSPACE_FORMAT,
    WORKSPACE_FORMAT_V2,
    WORKSPACE_FORMAT_V3,
    WORKSPACE_FORMAT_V4,
    WORKSPACE_KEYS,
    WORKSPACE_KEYS_V2,
    WORKSPACE_KEYS_V3,
    WORKSPACE_KEYS_V4,
)
from kgp.files.yaml_reader import NoAliasDumper, load_yaml, read_yaml_text
from kgp.robot import get_robot
from kgp.world.arm import HumanArm
from kgp.world.obstacles import (  # noqa: F401 - Box, Cylinder, Sphere, Obstacle, check_name, NAME_PATTERN are also kgp.world.workspace's names
    MAX_COORDINATE_M,
    NAME_PATTERN,
    SHAPES,
    Box,
    Cylinder,
    Obstacle,
    Sphere,
    check_name,
    three_numbers,
)
from kgp.world.regions import TaskRegion
from kgp.world.tool import Tool, get_tool, shipped_tools

#: The robot of a workspace file without a ``robot:`` key (every file written before there was a choice).
FILE_DEFAULT_ROBOT = "ur5e"
#: Most obstacles a workspace may hold (docs/formats.md, "Limits"), so that checks and time
#: limits stay bounded.
MAX_OBSTACLES = 256


@dataclass(frozen=True)
class Workspace:
    """A robot cell: the robot, where its base stands, and the obstacles.

    Attributes:
        name: identifier, stored in datasets and reports.
        robot: a shipped robot's name (``ur5e``, ``ur5``) or a URDF's path (:func:`kgp.robot.get_robot`;
            kept absolute, written relative to the YAML file's folder); always given, keyword only: a
            workspace never assumes a robot (a YAML file without ``robot:`` means the UR5e, its
            reader's default, :data:`FILE_DEFAULT_ROBOT`).
        base: robot base position in the world frame [m], (3,).
        obstacles: the boxes, cylinders and spheres, names unique.
        human: the worker's arm, or None (written as format /1 without a human and without round
            obstacles, /2 with a human and only boxes, /3 with any cylinder or sphere).
        tasks: the scene's task regions (:class:`kgp.world.regions.TaskRegion`, names unique), where
            task-like queries put the flange; a template's workspace has them (format /3).
        tool: the tool on the flange (:class:`kgp.world.tool.Tool`), or None: the bare arm (format /4).
        allowed_collisions: pairs of the robot's link names whose shapes are not tested against each
            other (an SRDF's ``disable_collisions``, a MoveIt scene's allowed collision matrix; format /4).
    """

    name: str
    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
    robot: str = field(kw_only=True)  # always given: a value never assumes its robot
    base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    human: HumanArm | None = None
    tasks: tuple[TaskRegion, ...] = field(default_factory=tuple)
    tool: Tool | None = None
    allowed_collisions: tuple[tuple[str, str], ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        check_name(self.name, "the workspace name")
        if self.tool is not None and not isinstance(self.tool, Tool):
            raise WorkspaceError(f"tool must be a Tool value or None, got {type(self.tool).__name__}")
        object.__setattr__(self, "allowed_collisions", _pairs(self.allowed_collisions))
        if self.human is not None and not isinstance(self.human, HumanArm):
            raise WorkspaceError(f"human must be a HumanArm value or None, got {type(self.human).__name__}")
        try:
            robot = get_robot(self.robot)
        except KgpError as exc:  # a refused URDF: the line that says what is supported
            raise WorkspaceError(f"robot: {exc}") from None
        object.__setattr__(self, "robot", robot.name)
        base = three_numbers(self.base, "base")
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
        object.__setattr__(self, "tasks", tuple(self.tasks))
        if not all(isinstance(task, TaskRegion) for task in self.tasks):
            raise WorkspaceError("tasks must be TaskRegion values")
        if len({task.name for task in self.tasks}) != len(self.tasks):
            raise WorkspaceError("task region names must be unique")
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
        """The oldest format that holds this workspace: /4 with a tool or allowed collisions, /3 with a cylinder,
        a sphere or task regions, else /2 with a human, else /1."""
        if self.tool is not None or self.allowed_collisions:
            return WORKSPACE_FORMAT_V4
        if self.tasks or any(obstacle.shape != "box" for obstacle in self.obstacles):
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
        if self.tasks:
            out["tasks"] = [task.to_dict() for task in self.tasks]
        if self.tool is not None:
            out["tool"] = _tool_entry(self.tool, relative_to)
        if self.allowed_collisions:
            out["allowed_collisions"] = [list(pair) for pair in self.allowed_collisions]
        return out

    def to_yaml(self, relative_to: str | os.PathLike | None = None) -> str:
        return yaml.dump(self.to_dict(relative_to), Dumper=NoAliasDumper, sort_keys=False, default_flow_style=None)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<workspace>", base_dir: str | os.PathLike | None = None) -> Workspace:
        """Build and validate a workspace; errors start with ``source``.

        A relative ``human.motion`` is resolved against ``base_dir`` (the YAML
        file's folder) and must exist there; without ``base_dir`` it is kept as given.
        """
        try:
            return _from_dict(data, base_dir)
        except WorkspaceError as exc:
            raise WorkspaceError(f"{source}: {exc}") from None

    @classmethod
    def from_yaml(cls, text: str, source: str = "<workspace>", base_dir: str | os.PathLike | None = None) -> Workspace:
        data = load_yaml(text, source, WorkspaceError)  # no aliases, no duplicate keys, bounded size
        return cls.from_dict(data, source, base_dir)


def _keys(keys) -> str:
    """Unknown keys as the message lists them: at most 80 characters, whatever the file holds."""
    # a key may be any YAML scalar, newlines and control characters included: those are shown quoted
    text = ", ".join(k[:40] if isinstance(k, str) and k.isprintable() else shown(k, 40) for k in list(keys)[:8])
    return text if len(text) <= 80 else text[:77] + "..."


def _pairs(raw: Any) -> tuple[tuple[str, str], ...]:
    """``allowed_collisions`` as sorted, unique pairs of link names, in their first order."""
    if isinstance(raw, (str, bytes)) or not hasattr(raw, "__iter__"):
        raise WorkspaceError(f"allowed_collisions must be a list of [link, link] pairs, got {shown(raw)}")
    out: list[tuple[str, str]] = []
    for index, pair in enumerate(raw):
        if isinstance(pair, (str, bytes)) or not hasattr(pair, "__len__") or len(pair) != 2 or not all(
                isinstance(name, str) and name for name in pair) or pair[0] == pair[1]:
            raise WorkspaceError(f"allowed_collisions[{index}] must be two different link names, got {shown(pair)}")
        key = (min(pair), max(pair))
        if key not in out:
            out.append(key)
    return tuple(out)


def _tool_entry(tool: Tool, relative_to: str | os.PathLike | None) -> Any:
    """A workspace's ``tool:``: the shipped name, the tool file (relative to ``relative_to``), or the mapping inline."""
    if tool.source in shipped_tools():
        return tool.source
    if tool.source:
        return tool.source if relative_to is None else Path(os.path.relpath(tool.source, relative_to)).as_posix()
    return {k: v for k, v in tool.to_dict().items() if k != "format"}


def _tool_from(raw: Any, base_dir: str | os.PathLike | None) -> Tool | None:
    if raw is None:
        return None
    return Tool.from_dict(raw) if isinstance(raw, dict) else get_tool(raw, base_dir)


def _from_dict(data: Any, base_dir: str | os.PathLike | None = None) -> Workspace:
    if not isinstance(data, dict):
        raise WorkspaceError("a workspace file must be a YAML mapping with keys " + ", ".join(WORKSPACE_KEYS))
    version = data.get("format")
    if "human" in data and version == WORKSPACE_FORMAT:
        raise WorkspaceError(f"the human section needs format {WORKSPACE_FORMAT_V2!r}; this file says {WORKSPACE_FORMAT!r}")
    if version not in (WORKSPACE_FORMAT, WORKSPACE_FORMAT_V2, WORKSPACE_FORMAT_V3, WORKSPACE_FORMAT_V4):
        raise WorkspaceError(f"format must be {WORKSPACE_FORMAT!r} or {WORKSPACE_FORMAT_V2!r} (or {WORKSPACE_FORMAT_V3!r}, "
                             f"which adds cylinders and spheres, or {WORKSPACE_FORMAT_V4!r}, which adds a tool), got {shown(version)}")
    keys = {WORKSPACE_FORMAT: WORKSPACE_KEYS, WORKSPACE_FORMAT_V2: WORKSPACE_KEYS_V2,
            WORKSPACE_FORMAT_V3: WORKSPACE_KEYS_V3}.get(version, WORKSPACE_KEYS_V4)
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
    boxes = [_obstacle_from_dict(raw, f"obstacles[{index}]", version in (WORKSPACE_FORMAT_V3, WORKSPACE_FORMAT_V4))
             for index, raw in enumerate(obstacles_raw)]
    human = _human_from_dict(data["human"], base_dir) if data.get("human") is not None else None
    tasks_raw = data.get("tasks") or []
    if not isinstance(tasks_raw, list):
        raise WorkspaceError("tasks must be a list of task regions (docs/formats.md, \"Task regions\")")
    tasks = tuple(TaskRegion.from_dict(raw, f"tasks[{index}]") for index, raw in enumerate(tasks_raw[:MAX_OBSTACLES + 1]))
    if len(tasks) > MAX_OBSTACLES:
        raise WorkspaceError(f"a workspace holds at most {MAX_OBSTACLES} task regions")
    name = data["name"]
    if isinstance(name, (int, float)) and not isinstance(name, bool):
        name = str(name)  # `name: 7` means the name "7"; a list or mapping is refused by the name rule
    return Workspace(
        name=name if name is not None else "",
        robot=_robot_path(data.get("robot", FILE_DEFAULT_ROBOT), base_dir),
        base=data.get("base", (0.0, 0.0, 0.0)),
        obstacles=tuple(boxes),
        human=human,
        tasks=tasks,
        tool=_tool_from(data.get("tool"), base_dir),
        allowed_collisions=data.get("allowed_collisions") or (),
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
    text = read_yaml_text(path, "workspace", WorkspaceError)
    return Workspace.from_yaml(text, source=str(path), base_dir=path.absolute().parent)


def save_workspace(workspace: Workspace, path: str | os.PathLike) -> None:
    """Write ``workspace`` as YAML, atomically; a motion file is referred to relative to ``path``."""
    atomic_write_text(path, workspace.to_yaml(relative_to=Path(path).absolute().parent))
