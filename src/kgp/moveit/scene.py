"""A PlanningScene's collision objects as kgp obstacles in the robot's base frame (see :mod:`kgp.moveit`)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from kgp.errors import InputError, SceneError, shown
from kgp.moveit.fields import (
    pose_matrix,
    read_field,
    read_list,
    read_mapping,
    read_number,
    read_rotation,
    read_vector,
    transform_matrix,
)
from kgp.world.rotations import matrix_rpy
from kgp.world.workspace import NAME_PATTERN, Box, Cylinder, Obstacle, Sphere

#: ``shape_msgs/SolidPrimitive`` type constants, and the names a hand-written scene may use.
PRIMITIVE_TYPES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone", 5: "prism"}
#: What each imported primitive's ``dimensions`` hold, in order.
DIMENSIONS = {"box": ("x", "y", "z"), "sphere": ("radius",), "cylinder": ("height", "radius")}
#: ``moveit_msgs/CollisionObject`` operations; only ADD (the default) and APPEND describe a whole scene.
OPERATIONS = {0: "ADD", 1: "REMOVE", 2: "APPEND", 3: "MOVE"}


#: The frame of a header that is left out: robowflex's compact YAML writes a header only for another frame.
DEFAULT_FRAME = "world"


def _frame(header: Any, label: str) -> str | None:
    """``header.frame_id`` without a leading ``/`` (MoveIt strips it); None when the header or its frame_id is
    absent (:data:`DEFAULT_FRAME` where the scene knows that frame)."""
    if header is None:
        return None
    frame = read_mapping(header, label).get("frame_id")
    if frame is None:
        return None
    if not isinstance(frame, str):
        raise SceneError(f"{label}.frame_id must be a frame name, got {shown(frame)}")
    return frame[1:] if frame.startswith("/") else frame


@dataclass(frozen=True)
class Frames:
    """The planning frame and the fixed frames a scene defines, as 4x4 poses in the planning frame."""

    planning: str
    fixed: dict[str, np.ndarray]

    def resolve(self, frame: str | None, label: str) -> np.ndarray:
        if frame is None:  # no header: robowflex's world where the scene has it, else the planning frame
            frame = DEFAULT_FRAME if DEFAULT_FRAME in self.fixed else ""
        if frame in ("", self.planning):
            return np.eye(4)
        if frame in self.fixed:
            return self.fixed[frame]
        known = ", ".join([repr(self.planning), *map(repr, self.fixed)])
        raise SceneError(f"{label}: frame {frame!r} is not the planning frame nor a fixed_frame_transforms child "
                         f"(known: {known}); robot links and other objects' frames are not resolved")


def scene_frames(scene: dict) -> Frames:
    """The planning frame (the frame of ``fixed_frame_transforms``, else of the robot state, else of the first
    object; a header left out is :data:`DEFAULT_FRAME`'s) and every fixed frame's pose in it."""
    transforms = read_list(scene.get("fixed_frame_transforms"), "fixed_frame_transforms")
    labels = [f"fixed_frame_transforms[{i}]" for i in range(len(transforms))]
    heads = [_frame(read_mapping(t, label).get("header"), f"{label}.header") for t, label in zip(transforms, labels)]
    state = scene.get("robot_state") or {}
    joint_state = read_mapping(state, "robot_state").get("joint_state") or {}
    objects = read_list(read_mapping(scene.get("world") or {}, "world").get("collision_objects"), "world.collision_objects")
    candidates = [h for h in heads if h] or [DEFAULT_FRAME for h in heads if h is None][:1] or [
        _frame(read_mapping(joint_state, "robot_state.joint_state").get("header"), "robot_state.joint_state.header") or ""]
    frames = [_frame(o.get("header"), "object header") for o in objects if isinstance(o, dict)]
    candidates += [DEFAULT_FRAME if f is None else f for f in frames]
    planning = next((c for c in candidates if c), "")
    fixed: dict[str, np.ndarray] = {}
    for t, label, head in zip(transforms, labels, heads):
        child = read_field(t, "child_frame_id", label)
        if not isinstance(child, str) or not child:
            raise SceneError(f"{label}.child_frame_id must be a frame name, got {shown(child)}")
        child = child.lstrip("/")
        head = DEFAULT_FRAME if head is None else head
        if head not in ("", planning):
            raise SceneError(f"{label} (child {child!r}) is given in frame {head!r}, not the planning frame {planning!r}; "
                             "MoveIt reads fixed frames only from the planning frame")
        body = read_mapping(read_field(t, "transform", label), f"{label}.transform")
        pose = transform_matrix(read_rotation(read_field(body, "rotation", f"{label}.transform"), f"{label}.transform.rotation"),
                          read_vector(read_field(body, "translation", f"{label}.transform"), f"{label}.transform.translation"))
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
    sizes = [read_number(v, f"{label}.dimensions") for v in dimensions]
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


def _check_object(raw: dict, label: str) -> int:
    """Refuse what a collision object may hold that kgp cannot represent; its operation, 0 (ADD) or 2 (APPEND)
    (MoveIt's constants; a name in any case, ``add`` or ``ADD``, means the same)."""
    operation = raw.get("operation", 0)
    if isinstance(operation, str):
        operation = {v: k for k, v in OPERATIONS.items()}.get(operation.upper(), operation)
    if isinstance(operation, bool) or not isinstance(operation, int) or operation not in (0, 2):
        known = isinstance(operation, int) and not isinstance(operation, bool)
        name = OPERATIONS.get(operation, shown(operation)) if known else shown(operation)
        raise SceneError(f"{label}: operation {name} changes an earlier scene; kgp imports a whole scene (ADD or APPEND)")
    for key, what in (("meshes", "meshes"), ("planes", "planes")):
        if read_list(raw.get(key), f"{label}.{key}"):
            raise SceneError(f"{label}: has {what}, which kgp does not import; allowed: primitives box, sphere, cylinder")
    if not read_list(raw.get("primitives"), f"{label}.primitives"):
        raise SceneError(f"{label}: has no primitives (box, sphere or cylinder)")
    return operation


def _refuse_octomap(raw: Any) -> None:
    """An empty ``world.octomap`` (``octomap_msgs/OctomapWithPose``, as echoed for a scene without one) passes;
    one that holds data, or that is not such a message (a string, a list), is refused."""
    if raw is None:
        return
    inner = read_mapping(raw, "world.octomap").get("octomap")
    if inner is not None and read_list(read_mapping(inner, "world.octomap.octomap").get("data"), "world.octomap.octomap.data"):
        raise SceneError("world.octomap holds an octomap, which kgp does not import; allowed: primitives box, sphere, cylinder")


def scene_obstacles(scene: Any, base: np.ndarray) -> list[Obstacle]:
    """Every primitive of ``scene``'s ``world.collision_objects`` as an obstacle in the base frame.

    Args:
        scene: the parsed PlanningScene mapping.
        base: the robot's base frame in the planning frame, (4, 4).

    Returns:
        one obstacle per primitive, named ``<id>`` (one primitive) or ``<id>.<k>`` (k from 0), sanitised and unique.
    """
    scene = read_mapping(scene, "the planning scene")
    if scene.get("is_diff") is True or str(scene.get("is_diff")).lower() == "true":  # robowflex may write 'true'
        raise SceneError("the scene is a diff (is_diff: true) of an earlier one; export the whole planning scene")
    world = read_mapping(read_field(scene, "world", "the planning scene"), "world")
    _refuse_octomap(world.get("octomap"))
    # robot_state.attached_collision_objects move with the robot: kgp.moveit.attached reads them as the tool
    objects = read_list(read_field(world, "collision_objects", "world"), "world.collision_objects")
    frames = scene_frames(scene)
    to_base = np.linalg.inv(base)
    taken: set[str] = set()
    ids: set[str] = set()
    obstacles: list[Obstacle] = []
    for index, raw in enumerate(objects):
        raw = read_mapping(raw, f"world.collision_objects[{index}]")
        ident = raw.get("id")
        if not isinstance(ident, str) or not ident:
            raise SceneError(f"world.collision_objects[{index}] has no id")
        label = f"object {ident!r}"
        if _check_object(raw, label) == 0 and ident in ids:
            raise SceneError(f"{label} is given twice (in MoveIt the second ADD replaces the first); give each object once")
        ids.add(ident)
        header = frames.resolve(_frame(raw.get("header"), f"{label}: header"), label)
        own = pose_matrix(raw["pose"], f"{label}: pose") if raw.get("pose") is not None else np.eye(4)
        primitives = read_list(raw.get("primitives"), f"{label}.primitives")
        poses = read_list(raw.get("primitive_poses"), f"{label}.primitive_poses")
        if len(poses) != len(primitives):
            raise SceneError(f"{label}: {len(primitives)} primitives but {len(poses)} primitive_poses; give one pose per primitive")
        for k, (primitive, shape_pose) in enumerate(zip(primitives, poses)):
            where = f"{label} primitive {k}" if len(primitives) > 1 else label
            primitive = read_mapping(primitive, f"{where}")
            kind = _primitive_type(read_field(primitive, "type", where), where)
            dimensions = read_list(read_field(primitive, "dimensions", where), f"{where}.dimensions")
            pose = to_base @ header @ own @ pose_matrix(shape_pose, f"{where}: primitive pose")
            name = sanitized(ident if len(primitives) == 1 else f"{ident}.{k}", taken)
            obstacles.append(_obstacle(kind, name, dimensions, pose, where))
    return obstacles
