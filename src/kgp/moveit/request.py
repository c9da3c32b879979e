"""A MotionPlanRequest's start and joint goal for a robot (see :mod:`kgp.moveit`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kgp.errors import SceneError, shown
from kgp.moveit.fields import read_field, read_list, read_mapping, read_number


def _joint_values(joint_state: Any, label: str) -> dict[str, float]:
    """``{name: position}`` of a ``sensor_msgs/JointState`` mapping (empty when absent)."""
    if joint_state is None:
        return {}
    state = read_mapping(joint_state, label)
    names = read_list(state.get("name"), f"{label}.name")
    positions = read_list(state.get("position"), f"{label}.position")
    if len(names) != len(positions):
        raise SceneError(f"{label}: {len(names)} names but {len(positions)} positions")
    out = {}
    for name, value in zip(names, positions):
        if not isinstance(name, str):
            raise SceneError(f"{label}.name must hold joint names, got {shown(name)}")
        out[name] = read_number(value, f"{label}: position of {name}")
    return out


def request_query(request: Any, scene: Any, joint_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal [rad] (6,) in ``joint_names``' order from a MotionPlanRequest and its scene's robot state."""
    request = read_mapping(request, "the request")
    if "goal_constraints" not in request and isinstance(request.get("request"), dict):
        request = request["request"]  # a MoveGroup goal or a GetMotionPlan call wraps the request
    current = _joint_values(read_mapping(read_mapping(scene, "the planning scene").get("robot_state") or {}, "robot_state")
                            .get("joint_state"), "robot_state.joint_state")
    start_state = read_mapping(request.get("start_state") or {}, "start_state")
    current.update(_joint_values(start_state.get("joint_state"), "start_state.joint_state"))
    missing = [n for n in joint_names if n not in current]
    if missing:
        raise SceneError(f"start_state: no position for {', '.join(missing)} (neither in the request's start_state "
                         "nor in the scene's robot_state)")
    goals = read_list(read_field(request, "goal_constraints", "the request"), "goal_constraints")
    if len(goals) != 1:
        raise SceneError(f"goal_constraints has {len(goals)} entries; kgp plans to one joint goal")
    goal = read_mapping(goals[0], "goal_constraints[0]")
    for key in ("position_constraints", "orientation_constraints", "visibility_constraints"):
        if read_list(goal.get(key), f"goal_constraints[0].{key}"):
            raise SceneError(f"goal_constraints[0] has {key}, which kgp does not import; give joint_constraints "
                             "(or plan to a pose with kgp plan --goal-pose)")
    targets: dict[str, float] = {}
    for i, raw in enumerate(read_list(goal.get("joint_constraints"), "goal_constraints[0].joint_constraints")):
        label = f"goal_constraints[0].joint_constraints[{i}]"
        raw = read_mapping(raw, label)
        name = read_field(raw, "joint_name", label)
        if not isinstance(name, str):
            raise SceneError(f"{label}.joint_name must be a joint name, got {shown(name)}")
        if name in targets:
            raise SceneError(f"{label}: joint {name!r} is constrained twice")
        targets[name] = read_number(read_field(raw, "position", label), f"{label}.position")
    missing = [n for n in joint_names if n not in targets]
    if missing:
        raise SceneError(f"goal_constraints[0]: no joint_constraints for {', '.join(missing)}")
    return (np.array([current[n] for n in joint_names]), np.array([targets[n] for n in joint_names]))
