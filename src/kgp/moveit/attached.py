"""What a PlanningScene says about the robot itself: the objects attached to its tool links (the tool) and
the allowed collision matrix (link pairs not checked). See :mod:`kgp.moveit`.

An attached object (``robot_state.attached_collision_objects``) on the robot's tool frame link
(``tool0``) or the link it is fixed to (``wrist_3_link`` on the UR robots) becomes the workspace's
tool: its primitives, posed in that link's frame (a header naming the link or none), as
:class:`kgp.world.tool.ToolShape` values in tool0's frame; its ``touch_links`` become allowed pairs with
tool0. The matrix's true entries between two robot links, or between a robot link and an attached
object (then tool0), are allowed pairs; entries naming a world object are not honoured (kgp checks
every object against every link) and come back as notes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kgp.errors import SceneError, WorkspaceError, shown
from kgp.moveit.fields import pose_matrix, read_field, read_list, read_mapping, read_number
from kgp.moveit.scene import DIMENSIONS, _primitive_type, sanitized
from kgp.robot import Robot
from kgp.world.rotations import matrix_rpy
from kgp.world.tool import Tool, ToolShape


def _link_to_tool(robot: Robot, link: str) -> np.ndarray:
    """``link``'s frame in tool0's (4, 4), for a tool link (tool0 or its parent); SceneError for another link."""
    names = robot.link_names
    if link not in names[-2:]:
        raise SceneError(f"robot_state: an object attached to {link!r}; kgp carries a tool on {names[-1]!r} or "
                         f"{names[-2]!r} only")
    frames = robot.link_frames(np.zeros(robot.dof))
    return np.linalg.inv(frames[7]) @ frames[names.index(link)]


def _shape(kind: str, dimensions: list, pose: np.ndarray, label: str) -> ToolShape:
    if len(dimensions) != len(DIMENSIONS[kind]):
        raise SceneError(f"{label}: a {kind} needs {len(DIMENSIONS[kind])} dimensions ({', '.join(DIMENSIONS[kind])} [m])")
    sizes = [read_number(v, f"{label}.dimensions") for v in dimensions]
    centre, rpy = tuple(float(v) for v in pose[:3, 3]), matrix_rpy(pose[:3, :3])
    try:
        if kind == "box":
            return ToolShape("box", centre, size=tuple(sizes), rpy=rpy)
        if kind == "cylinder":
            return ToolShape("cylinder", centre, radius=sizes[1], length=sizes[0], rpy=rpy)
        return ToolShape("sphere", centre, radius=sizes[0])
    except WorkspaceError as exc:
        raise SceneError(f"{label}: {exc}") from None


def attached_tool(scene: Any, robot: Robot) -> tuple[Tool | None, list[str], list[tuple[str, str]]]:
    """(the tool made of the objects attached to the tool links or None, their ids, allowed (tool0, link) pairs
    from their ``touch_links`` that name robot links)."""
    state = read_mapping(scene.get("robot_state") or {}, "robot_state")
    attached = read_list(state.get("attached_collision_objects"), "robot_state.attached_collision_objects")
    shapes, ids, touching = [], [], []
    for index, raw in enumerate(attached):
        raw = read_mapping(raw, f"robot_state.attached_collision_objects[{index}]")
        link = read_field(raw, "link_name", f"robot_state.attached_collision_objects[{index}]")
        body = read_mapping(read_field(raw, "object", f"robot_state.attached_collision_objects[{index}]"), "object")
        ident = body.get("id")
        label = f"attached object {shown(ident)}"
        if not isinstance(link, str):
            raise SceneError(f"{label}: link_name must be a link name, got {shown(link)}")
        to_tool = _link_to_tool(robot, link.lstrip("/"))
        frame = read_mapping(body.get("header") or {}, f"{label}: header").get("frame_id") or link
        if not isinstance(frame, str) or frame.lstrip("/") != link.lstrip("/"):
            raise SceneError(f"{label}: posed in frame {shown(frame)}; kgp reads attached objects in their link's frame")
        for key in ("meshes", "planes"):
            if read_list(body.get(key), f"{label}.{key}"):
                raise SceneError(f"{label}: has {key}, which kgp does not import; allowed: primitives box, sphere, cylinder")
        own = pose_matrix(body["pose"], f"{label}: pose") if body.get("pose") is not None else np.eye(4)
        primitives = read_list(body.get("primitives"), f"{label}.primitives")
        poses = read_list(body.get("primitive_poses"), f"{label}.primitive_poses")
        if not primitives or len(poses) != len(primitives):
            raise SceneError(f"{label}: give one or more primitives, one primitive pose each")
        for k, (primitive, shape_pose) in enumerate(zip(primitives, poses)):
            where = f"{label} primitive {k}"
            primitive = read_mapping(primitive, where)
            kind = _primitive_type(read_field(primitive, "type", where), where)
            dimensions = read_list(read_field(primitive, "dimensions", where), f"{where}.dimensions")
            shapes.append(_shape(kind, dimensions, to_tool @ own @ pose_matrix(shape_pose, f"{where}: pose"), where))
        ids.append(str(ident))
        touching += [(robot.link_names[-1], name) for name in read_list(raw.get("touch_links"), f"{label}.touch_links")
                     if isinstance(name, str) and name in robot.link_names[:-1]]
    if not shapes:
        return None, [], []
    try:
        return Tool(sanitized(ids[0], set()), tuple(shapes)), ids, touching
    except WorkspaceError as exc:
        raise SceneError(f"robot_state: the attached objects as a tool: {exc}") from None


def _matrix_rows(matrix: dict) -> tuple[list, list]:
    names = read_list(matrix.get("entry_names"), "allowed_collision_matrix.entry_names")
    rows = []
    for index, row in enumerate(read_list(matrix.get("entry_values"), "allowed_collision_matrix.entry_values")):
        row = row.get("enabled") if isinstance(row, dict) else row  # the message form, or robowflex's bare lists
        rows.append(read_list(row, f"allowed_collision_matrix.entry_values[{index}]"))
    if len(rows) != len(names) or any(len(row) != len(names) for row in rows):
        raise SceneError(f"allowed_collision_matrix: {len(names)} entry_names need as many entry_values of as many values each")
    return names, rows


def allowed_pairs(scene: Any, robot: Robot, tool_ids: list[str]) -> tuple[list[tuple[str, str]], list[str]]:
    """(allowed link pairs from the scene's ``allowed_collision_matrix``, notes on the entries kgp does not honour)."""
    matrix = scene.get("allowed_collision_matrix")
    if matrix is None:
        return [], []
    names, rows = _matrix_rows(read_mapping(matrix, "allowed_collision_matrix"))
    links, tool = set(robot.link_names), robot.link_names[-1]
    named = [tool if name in tool_ids else name for name in names]
    pairs, ignored = [], set()
    for i, row in enumerate(rows):
        for j in range(i + 1, len(names)):
            if row[j] is not True and str(row[j]).lower() != "true":
                continue
            a, b = named[i], named[j]
            if a in links and b in links and a != b:
                pairs.append((a, b))
            elif a != b:
                ignored.add(f"{names[i]}-{names[j]}")
    notes = [f"allowed_collision_matrix: {len(ignored)} allowed pair(s) name an object or a link kgp does not model "
             f"(e.g. {sorted(ignored)[0]}); kgp checks them"] if ignored else []
    return pairs, notes
