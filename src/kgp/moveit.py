"""MoveIt planning scenes and motion plan requests (YAML) as kgp workspaces and problems.

:func:`import_scene` reads the ``world.collision_objects`` of a ``moveit_msgs/PlanningScene``
written as YAML (``rostopic echo``, ``ros2 topic echo``, a saved message) and returns their
solid primitives as kgp obstacles in the robot's base frame. Each primitive's pose in the
planning frame is, as in MoveIt 1 from Noetic (1.1, PR #2037) and MoveIt 2:

    T(header.frame_id) * T(object pose) * T(primitive pose)

where ``T(header.frame_id)`` is the identity for the planning frame and a
``fixed_frame_transforms`` entry's transform for its ``child_frame_id``. A scene without
object poses (MoveIt before Noetic) reads the primitive poses in the header frame, which is
the same product with an identity object pose. The base pose ``--base`` (the robot's base
frame in the planning frame) then takes every pose into the base frame. Box dimensions are
full extents, a cylinder's are ``[height, radius]`` about its own z axis, a sphere's
``[radius]`` (``shape_msgs/SolidPrimitive``).

:func:`request_query` reads a ``moveit_msgs/MotionPlanRequest``: the start from
``start_state.joint_state`` over the scene's ``robot_state`` (MoveIt reads the request's
start state as a difference to the current state), the goal from the one
``goal_constraints`` entry's ``joint_constraints``. Joints that are not the robot's (a
gripper's) are ignored; a robot joint with no value is an error.

Everything kgp cannot represent is refused with one line naming the object and what is
wrong (:class:`kgp.errors.SceneError`): meshes, planes, cones and prisms, octomaps,
attached objects, frames other than the planning frame and the fixed frames, quaternions
that are not unit (all-zero is the identity, as in MoveIt), REMOVE/MOVE operations and
scene diffs.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kgp._yaml import MAX_YAML_BYTES, load_yaml
from kgp.errors import InputError, SceneError, shown
from kgp.rotations import matrix_rpy, quaternion_matrix
from kgp.workspace import NAME_PATTERN, Box, Cylinder, Obstacle, Sphere, Workspace

#: ``shape_msgs/SolidPrimitive`` type constants, and the names a hand-written scene may use.
PRIMITIVE_TYPES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone", 5: "prism"}
#: What each imported primitive's ``dimensions`` hold, in order.
DIMENSIONS = {"box": ("x", "y", "z"), "sphere": ("radius",), "cylinder": ("height", "radius")}
#: ``moveit_msgs/CollisionObject`` operations; only ADD (the default) and APPEND describe a whole scene.
OPERATIONS = {0: "ADD", 1: "REMOVE", 2: "APPEND", 3: "MOVE"}
#: Largest |norm - 1| of a quaternion taken as unit (then normalised, as MoveIt does); hand-written
#: scenes round 1/sqrt(2) to 4 digits (norm off by 1e-5).
QUATERNION_TOLERANCE = 1e-3


def _number(value: Any, label: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"{label} must be a number, got {shown(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise SceneError(f"{label} must be finite, got {shown(value)}")
    return number


def _mapping(value: Any, label: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{label} must be a mapping, got {shown(value)}")
    return value


def _list(value: Any, label: str) -> list:
    if value is None:
        return []
    if not isinstance(value, list):
        raise SceneError(f"{label} must be a list, got {shown(value)}")
    return value


def _field(data: dict, key: str, label: str) -> Any:
    if key not in data:
        raise SceneError(f"{label} has no {key!r}")
    return data[key]


def _rotation(quaternion: Any, label: str) -> np.ndarray:
    """The rotation (3, 3) of a ``{x, y, z, w}`` mapping; all zeros is the identity (an unset ROS 1 message)."""
    q = _mapping(quaternion, label)
    values = np.array([_number(_field(q, k, label), f"{label}.{k}") for k in ("x", "y", "z", "w")])
    norm = math.hypot(*values)  # no overflow warning for a huge component: the norm is then inf, and refused
    if norm == 0.0:
        return np.eye(3)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise SceneError(f"{label} is not a unit quaternion (norm {norm:.6g}; x, y, z, w must have norm 1)")
    return quaternion_matrix(values / norm)


def _vector(point: Any, label: str) -> np.ndarray:
    p = _mapping(point, label)
    return np.array([_number(_field(p, k, label), f"{label}.{k}") for k in ("x", "y", "z")])


def _transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, translation
    return out


def pose_matrix(pose: Any, label: str) -> np.ndarray:
    """The 4x4 transform of a ``geometry_msgs/Pose`` mapping (``position``, ``orientation``)."""
    pose = _mapping(pose, label)
    return _transform(_rotation(_field(pose, "orientation", label), f"{label}.orientation"),
                      _vector(_field(pose, "position", label), f"{label}.position"))


def parse_base(text: str) -> np.ndarray:
    """``--base x,y,z[,qx,qy,qz,qw]`` [m] -> the base frame's pose in the planning frame, (4, 4)."""
    parts = [p for p in str(text).replace(" ", ",").split(",") if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise SceneError(f"--base must be x,y,z or x,y,z,qx,qy,qz,qw (numbers), got {shown(text)}") from None
    if len(values) not in (3, 7) or not all(math.isfinite(v) for v in values):
        raise SceneError(f"--base must be 3 or 7 finite numbers (x,y,z [m], then a quaternion qx,qy,qz,qw), got {shown(text)}")
    rotation = np.eye(3) if len(values) == 3 else _rotation(dict(zip("xyzw", values[3:])), "--base's quaternion")
    return _transform(rotation, np.array(values[:3]))


def _frame(header: Any, label: str) -> str:
    """``header.frame_id`` without a leading ``/`` (MoveIt strips it); ``""`` when absent."""
    if header is None:
        return ""
    frame = _mapping(header, label).get("frame_id", "")
    if frame is None:
        return ""
    if not isinstance(frame, str):
        raise SceneError(f"{label}.frame_id must be a frame name, got {shown(frame)}")
    return frame[1:] if frame.startswith("/") else frame


@dataclass(frozen=True)
class Frames:
    """The planning frame and the fixed frames a scene defines, as 4x4 poses in the planning frame."""

    planning: str
    fixed: dict[str, np.ndarray]

    def resolve(self, frame: str, label: str) -> np.ndarray:
        if frame in ("", self.planning):
            return np.eye(4)
        if frame in self.fixed:
            return self.fixed[frame]
        known = ", ".join([repr(self.planning), *map(repr, self.fixed)])
        raise SceneError(f"{label}: frame {frame!r} is not the planning frame nor a fixed_frame_transforms child "
                         f"(known: {known}); robot links and other objects' frames are not resolved")


def scene_frames(scene: dict) -> Frames:
    """The planning frame (the frame of ``fixed_frame_transforms``, else of the robot state, else of the first
    object) and every fixed frame's pose in it."""
    transforms = _list(scene.get("fixed_frame_transforms"), "fixed_frame_transforms")
    labels = [f"fixed_frame_transforms[{i}]" for i in range(len(transforms))]
    heads = [_frame(_mapping(t, label).get("header"), f"{label}.header") for t, label in zip(transforms, labels)]
    state = scene.get("robot_state") or {}
    joint_state = _mapping(state, "robot_state").get("joint_state") or {}
    objects = _list(_mapping(scene.get("world") or {}, "world").get("collision_objects"), "world.collision_objects")
    candidates = [h for h in heads if h] or [_frame(_mapping(joint_state, "robot_state.joint_state").get("header"),
                                                    "robot_state.joint_state.header")]
    candidates += [_frame(o.get("header"), "object header") for o in objects if isinstance(o, dict)]
    planning = next((c for c in candidates if c), "")
    fixed: dict[str, np.ndarray] = {}
    for t, label, head in zip(transforms, labels, heads):
        child = _field(t, "child_frame_id", label)
        if not isinstance(child, str) or not child:
            raise SceneError(f"{label}.child_frame_id must be a frame name, got {shown(child)}")
        child = child.lstrip("/")
        if head not in ("", planning):
            raise SceneError(f"{label} (child {child!r}) is given in frame {head!r}, not the planning frame {planning!r}; "
                             "MoveIt reads fixed frames only from the planning frame")
        body = _mapping(_field(t, "transform", label), f"{label}.transform")
        pose = _transform(_rotation(_field(body, "rotation", f"{label}.transform"), f"{label}.transform.rotation"),
                          _vector(_field(body, "translation", f"{label}.transform"), f"{label}.transform.translation"))
        if child != planning:
            fixed[child] = pose
    return Frames(planning, fixed)


def _primitive_type(raw: Any, label: str) -> str:
    kind = PRIMITIVE_TYPES.get(raw) if isinstance(raw, int) and not isinstance(raw, bool) else (
        raw.lower() if isinstance(raw, str) else None)
    if kind not in DIMENSIONS:
        what = f"type {kind}" if kind in PRIMITIVE_TYPES.values() else f"unknown type {shown(raw)}"
        raise SceneError(f"{label}: {what} is not supported; allowed: box (1), sphere (2), cylinder (3)")
    return kind


def sanitized(name: str, taken: set[str]) -> str:
    """``name`` under the workspace name rule (other characters become ``_``), made unique among ``taken``."""
    text = re.sub(r"[^A-Za-z0-9_.\-]", "_", name) or "object"
    if text[0] in ".-":
        text = "_" + text
    text = text[:64]
    candidate, count = text, 1
    while candidate in taken:
        count += 1
        suffix = f"-{count}"
        candidate = text[: 64 - len(suffix)] + suffix
    assert NAME_PATTERN.fullmatch(candidate)
    taken.add(candidate)
    return candidate


def _obstacle(kind: str, name: str, dimensions: list, pose: np.ndarray, label: str) -> Obstacle:
    """The obstacle of one primitive whose frame is ``pose`` (4x4, base frame)."""
    if len(dimensions) != len(DIMENSIONS[kind]):
        raise SceneError(f"{label}: a {kind} needs {len(DIMENSIONS[kind])} dimensions "
                         f"({', '.join(DIMENSIONS[kind])} [m]), got {len(dimensions)}")
    sizes = [_number(v, f"{label}.dimensions") for v in dimensions]
    center = tuple(float(v) for v in pose[:3, 3])
    rpy = matrix_rpy(pose[:3, :3])
    try:
        if kind == "box":
            return Box(name, center, tuple(sizes), rpy)
        if kind == "cylinder":
            return Cylinder(name, center, radius=sizes[1], length=sizes[0], rpy=rpy)
        return Sphere(name, center, radius=sizes[0])
    except InputError as exc:
        raise SceneError(f"{label}: {exc}") from None


def _check_object(raw: dict, label: str) -> None:
    """Refuse what a collision object may hold that kgp cannot represent."""
    operation = raw.get("operation", 0)
    if isinstance(operation, str):
        operation = {v: k for k, v in OPERATIONS.items()}.get(operation.upper(), operation)
    if isinstance(operation, bool) or not isinstance(operation, int) or operation not in (0, 2):
        known = isinstance(operation, int) and not isinstance(operation, bool)
        name = OPERATIONS.get(operation, shown(operation)) if known else shown(operation)
        raise SceneError(f"{label}: operation {name} changes an earlier scene; kgp imports a whole scene (ADD or APPEND)")
    for key, what in (("meshes", "meshes"), ("planes", "planes")):
        if _list(raw.get(key), f"{label}.{key}"):
            raise SceneError(f"{label}: has {what}, which kgp does not import; allowed: primitives box, sphere, cylinder")
    if not _list(raw.get("primitives"), f"{label}.primitives"):
        raise SceneError(f"{label}: has no primitives (box, sphere or cylinder)")


def scene_obstacles(scene: Any, base: np.ndarray) -> list[Obstacle]:
    """Every primitive of ``scene``'s ``world.collision_objects`` as an obstacle in the base frame.

    Args:
        scene: the parsed PlanningScene mapping.
        base: the robot's base frame in the planning frame, (4, 4).

    Returns:
        one obstacle per primitive, named ``<id>`` (one primitive) or ``<id>.<k>`` (k from 0), sanitised and unique.
    """
    scene = _mapping(scene, "the planning scene")
    if scene.get("is_diff") is True:
        raise SceneError("the scene is a diff (is_diff: true) of an earlier one; export the whole planning scene")
    world = _mapping(_field(scene, "world", "the planning scene"), "world")
    octomap = ((world.get("octomap") or {}).get("octomap") or {}) if isinstance(world.get("octomap"), dict) else {}
    if isinstance(octomap, dict) and _list(octomap.get("data"), "world.octomap.octomap.data"):
        raise SceneError("world.octomap holds an octomap, which kgp does not import; allowed: primitives box, sphere, cylinder")
    state = _mapping(scene.get("robot_state") or {}, "robot_state")
    attached = _list(state.get("attached_collision_objects"), "robot_state.attached_collision_objects")
    if attached:
        first = attached[0].get("object", {}).get("id", "?") if isinstance(attached[0], dict) else "?"
        raise SceneError(f"robot_state: attached object {shown(first)} moves with the robot; kgp imports world objects only")
    objects = _list(_field(world, "collision_objects", "world"), "world.collision_objects")
    frames = scene_frames(scene)
    to_base = np.linalg.inv(base)
    taken: set[str] = set()
    ids: set[str] = set()
    obstacles: list[Obstacle] = []
    for index, raw in enumerate(objects):
        raw = _mapping(raw, f"world.collision_objects[{index}]")
        ident = raw.get("id")
        if not isinstance(ident, str) or not ident:
            raise SceneError(f"world.collision_objects[{index}] has no id")
        label = f"object {ident!r}"
        if ident in ids and raw.get("operation", 0) in (0, "ADD"):
            raise SceneError(f"{label} is given twice (in MoveIt the second ADD replaces the first); give each object once")
        ids.add(ident)
        _check_object(raw, label)
        header = frames.resolve(_frame(raw.get("header"), f"{label}: header"), label)
        own = pose_matrix(raw["pose"], f"{label}: pose") if raw.get("pose") is not None else np.eye(4)
        primitives = _list(raw.get("primitives"), f"{label}.primitives")
        poses = _list(raw.get("primitive_poses"), f"{label}.primitive_poses")
        if len(poses) != len(primitives):
            raise SceneError(f"{label}: {len(primitives)} primitives but {len(poses)} primitive_poses; give one pose per primitive")
        for k, (primitive, shape_pose) in enumerate(zip(primitives, poses)):
            where = f"{label} primitive {k}" if len(primitives) > 1 else label
            primitive = _mapping(primitive, f"{where}")
            kind = _primitive_type(_field(primitive, "type", where), where)
            dimensions = _list(_field(primitive, "dimensions", where), f"{where}.dimensions")
            pose = to_base @ header @ own @ pose_matrix(shape_pose, f"{where}: primitive pose")
            name = sanitized(ident if len(primitives) == 1 else f"{ident}.{k}", taken)
            obstacles.append(_obstacle(kind, name, dimensions, pose, where))
    return obstacles


def _joint_values(joint_state: Any, label: str) -> dict[str, float]:
    """``{name: position}`` of a ``sensor_msgs/JointState`` mapping (empty when absent)."""
    if joint_state is None:
        return {}
    state = _mapping(joint_state, label)
    names = _list(state.get("name"), f"{label}.name")
    positions = _list(state.get("position"), f"{label}.position")
    if len(names) != len(positions):
        raise SceneError(f"{label}: {len(names)} names but {len(positions)} positions")
    out = {}
    for name, value in zip(names, positions):
        if not isinstance(name, str):
            raise SceneError(f"{label}.name must hold joint names, got {shown(name)}")
        out[name] = _number(value, f"{label}: position of {name}")
    return out


def request_query(request: Any, scene: Any, joint_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal [rad] (6,) in ``joint_names``' order from a MotionPlanRequest and its scene's robot state."""
    request = _mapping(request, "the request")
    if "goal_constraints" not in request and isinstance(request.get("request"), dict):
        request = request["request"]  # a MoveGroup goal or a GetMotionPlan call wraps the request
    current = _joint_values(_mapping(_mapping(scene, "the planning scene").get("robot_state") or {}, "robot_state")
                            .get("joint_state"), "robot_state.joint_state")
    start_state = _mapping(request.get("start_state") or {}, "start_state")
    current.update(_joint_values(start_state.get("joint_state"), "start_state.joint_state"))
    missing = [n for n in joint_names if n not in current]
    if missing:
        raise SceneError(f"start_state: no position for {', '.join(missing)} (neither in the request's start_state "
                         "nor in the scene's robot_state)")
    goals = _list(_field(request, "goal_constraints", "the request"), "goal_constraints")
    if len(goals) != 1:
        raise SceneError(f"goal_constraints has {len(goals)} entries; kgp plans to one joint goal")
    goal = _mapping(goals[0], "goal_constraints[0]")
    for key in ("position_constraints", "orientation_constraints", "visibility_constraints"):
        if _list(goal.get(key), f"goal_constraints[0].{key}"):
            raise SceneError(f"goal_constraints[0] has {key}, which kgp does not import; give joint_constraints "
                             "(or plan to a pose with kgp plan --goal-pose)")
    targets: dict[str, float] = {}
    for i, raw in enumerate(_list(goal.get("joint_constraints"), "goal_constraints[0].joint_constraints")):
        label = f"goal_constraints[0].joint_constraints[{i}]"
        raw = _mapping(raw, label)
        name = _field(raw, "joint_name", label)
        if not isinstance(name, str):
            raise SceneError(f"{label}.joint_name must be a joint name, got {shown(name)}")
        if name in targets:
            raise SceneError(f"{label}: joint {name!r} is constrained twice")
        targets[name] = _number(_field(raw, "position", label), f"{label}.position")
    missing = [n for n in joint_names if n not in targets]
    if missing:
        raise SceneError(f"goal_constraints[0]: no joint_constraints for {', '.join(missing)}")
    return (np.array([current[n] for n in joint_names]), np.array([targets[n] for n in joint_names]))


def read_yaml_file(path: str | os.PathLike, what: str) -> Any:
    """A YAML file through kgp's strict reader; SceneError (one line) if it cannot be read."""
    path = Path(path)
    try:
        if path.is_file() and path.stat().st_size > MAX_YAML_BYTES:
            raise SceneError(f"{path}: {path.stat().st_size} bytes; kgp reads YAML of at most {MAX_YAML_BYTES}")
        text = path.read_text()
    except FileNotFoundError:
        raise SceneError(f"{path}: no such {what} file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: cannot read: {exc.__class__.__name__}") from None
    return load_yaml(text, str(path), SceneError)


@dataclass(frozen=True)
class Imported:
    """What :func:`import_scene` made.

    Attributes:
        workspace: the obstacles in the robot's base frame (``base`` at the origin).
        start, goal: the request's query [rad] (6,), or None without a request.
    """

    workspace: Workspace
    start: np.ndarray | None = None
    goal: np.ndarray | None = None


def import_scene(scene_path: str | os.PathLike, robot: str, base: str, name: str,
                 request_path: str | os.PathLike | None = None) -> Imported:
    """Read a MoveIt planning scene (and a motion plan request) as a workspace for ``robot``.

    Args:
        scene_path: the PlanningScene YAML.
        robot: a shipped robot's name or a URDF path (:func:`kgp.robot.get_robot`).
        base: ``x,y,z[,qx,qy,qz,qw]``: the robot's base frame in the scene's planning frame [m].
        name: the workspace's name.
        request_path: a MotionPlanRequest YAML, or None.

    Raises:
        SceneError: one line naming the file, the object and what is wrong.
    """
    from kgp.robot import get_robot  # noqa: PLC0415

    model = get_robot(robot)  # a refused URDF: its own one line
    pose = parse_base(base)
    scene = read_yaml_file(scene_path, "planning scene")
    if isinstance(scene, dict) and "world" not in scene and isinstance(scene.get("scene"), dict):
        scene = scene["scene"]  # a GetPlanningScene response wraps the scene
    try:
        obstacles = scene_obstacles(scene, pose)
    except SceneError as exc:
        raise SceneError(f"{scene_path}: {exc}") from None
    try:
        workspace = Workspace(name=name, obstacles=tuple(obstacles), robot=model.name)
    except InputError as exc:  # e.g. an obstacle around the base, or too many obstacles
        raise SceneError(f"{scene_path}: {exc}") from None
    if request_path is None:
        return Imported(workspace)
    request = read_yaml_file(request_path, "motion plan request")
    try:
        start, goal = request_query(request, scene, model.joint_names)
    except SceneError as exc:
        raise SceneError(f"{request_path}: {exc}") from None
    return Imported(workspace, start, goal)
