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
frames other than the planning frame and the fixed frames, quaternions
that are not unit (all-zero is the identity, as in MoveIt), REMOVE/MOVE operations and
scene diffs. Objects attached to the tool links become the workspace's tool and the scene's
allowed collision matrix its allowed pairs (:mod:`kgp.moveit.attached`); an SRDF's
``disable_collisions`` are allowed pairs too (:mod:`kgp.moveit.srdf`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from kgp.errors import InputError, SceneError
from kgp.files.yaml_reader import load_yaml, read_yaml_text
from kgp.moveit.attached import allowed_pairs, attached_tool
from kgp.moveit.fields import parse_base
from kgp.moveit.request import request_query
from kgp.moveit.scene import sanitized, scene_obstacles
from kgp.world.workspace import Workspace

__all__ = ["Imported", "import_scene", "parse_base", "read_yaml_file", "request_query", "sanitized", "scene_obstacles"]


def read_yaml_file(path: str | os.PathLike, what: str) -> Any:
    """A YAML file through kgp's strict reader; SceneError (one line) if it cannot be read."""
    return load_yaml(read_yaml_text(path, what, SceneError), str(path), SceneError)


@dataclass(frozen=True)


class Imported:
    """What :func:`import_scene` made.

    Attributes:
        workspace: the obstacles in the robot's base frame (``base`` at the origin).
        start, goal: the request's query [rad] (6,), or None without a request.
        notes: what was read but not honoured, one line each.
    """

    workspace: Workspace
    start: np.ndarray | None = None
    goal: np.ndarray | None = None
    notes: tuple[str, ...] = ()


def import_scene(scene_path: str | os.PathLike, robot: str, base: str, name: str,
                 request_path: str | os.PathLike | None = None, tool: str | None = None,
                 srdf: str | os.PathLike | None = None) -> Imported:
    """Read a MoveIt planning scene (and a motion plan request) as a workspace for ``robot``.

    Args:
        scene_path: the PlanningScene YAML.
        robot: a shipped robot's name or a URDF path (:func:`kgp.robot.get_robot`).
        base: ``x,y,z[,qx,qy,qz,qw]``: the robot's base frame in the scene's planning frame [m].
        name: the workspace's name.
        request_path: a MotionPlanRequest YAML, or None.
        tool: a shipped tool or a tool file (:func:`kgp.world.tool.get_tool`) instead of the objects attached to the tool links.
        srdf: an SRDF whose ``disable_collisions`` between the robot's links are allowed pairs, or None.

    Raises:
        SceneError: one line naming the file, the object and what is wrong.
    """
    from kgp.robot import get_robot

    model = get_robot(robot)  # a refused URDF: its own one line
    pose = parse_base(base)
    scene = read_yaml_file(scene_path, "planning scene")
    if isinstance(scene, dict) and "world" not in scene and isinstance(scene.get("scene"), dict):
        scene = scene["scene"]  # a GetPlanningScene response wraps the scene
    try:
        obstacles = scene_obstacles(scene, pose)
        carried, ids, pairs = attached_tool(scene, model)
        matrix, notes = allowed_pairs(scene, model, ids)
    except SceneError as exc:
        raise SceneError(f"{scene_path}: {exc}") from None
    notes = list(notes)
    if tool is not None:
        from kgp.world.tool import get_tool

        notes += [f"--tool {tool} replaces the attached object(s) {', '.join(ids)}"] if ids else []
        carried = get_tool(tool)
    if srdf is not None:
        from kgp.geometry.urdf import read_urdf
        from kgp.moveit.srdf import read_srdf, robot_pairs

        kept, dropped = robot_pairs(read_srdf(srdf), read_urdf(model.urdf_path, strict=False).links)
        pairs += kept
        notes += [f"{srdf}: {dropped} disable_collisions pair(s) name links {model.name} does not have; left out"] if dropped else []
    try:
        workspace = Workspace(name=name, obstacles=tuple(obstacles), robot=model.name, tool=carried,
                              allowed_collisions=tuple(pairs + matrix))
    except InputError as exc:  # e.g. an obstacle around the base, or too many obstacles
        raise SceneError(f"{scene_path}: {exc}") from None
    if request_path is None:
        return Imported(workspace, notes=tuple(notes))
    request = read_yaml_file(request_path, "motion plan request")
    try:
        start, goal = request_query(request, scene, model.joint_names)
        model.validate(start, "the start state")
        model.validate(goal, "the joint goal")
    except InputError as exc:  # a missing joint, or a start or goal outside the robot's joint limits
        raise SceneError(f"{request_path}: {exc}") from None
    return Imported(workspace, start, goal, tuple(notes))
