"""Hand-built contact cases for comparing the backends: a box face, a rotated box, an edge and a
corner beside the forearm; a sphere, a cylinder's side, flat face and rim, a rotated cylinder;
self-contacts, the base housing, the worker's hand at the flange, and a tool on the flange (a
gripper's finger at a box, its housing at a sphere, the gripper folded onto the forearm).

Each case is a one-parameter family (a box or the arm moved along a line, a
joint turned) solved by bisection, with the fast backend's exact clearance,
for a gap of +1 mm (apart), 0 (touching) or -1 mm (inside).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kgp.backends.model import collision_model
from kgp.geometry import Scene, read_urdf
from kgp.geometry.scene import pack_human
from kgp.robot import UR5E
from kgp.scenes import TABLE
from kgp.world.arm import HumanArm
from kgp.world.tool import get_tool
from kgp.world.workspace import Box, Cylinder, Sphere, Workspace

#: Gaps [m] every family is solved for.
GAPS = (0.001, 0.0, -0.001)
#: The robot of every case (their configurations and distances are the UR5e's).
ROBOT = "ur5e"
#: Upper arm and forearm straight up.
UPRIGHT = np.array([0.0, -np.pi / 2, 0.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class Case:
    """One hand-built configuration: the workspace, the robot's configuration [rad] (6,), the arm's joints (4, 3) or None,
    and the exact clearance [m] it was built for."""

    name: str
    workspace: Workspace
    q: np.ndarray
    human: np.ndarray | None
    gap: float


def _clearance(workspace: Workspace, q: np.ndarray, human: np.ndarray | None) -> float:
    from kgp.backends.fast import arm_segments

    model = collision_model(workspace, UR5E)  # the workspace's tool and allowed pairs, as the checkers build them
    robot = read_urdf(model.urdf)
    scene = Scene(robot, workspace.base, workspace.obstacles, allowed=model.allowed_indices(robot.links))
    arm = None if human is None else pack_human(arm_segments(workspace.human, human), workspace.human.radii)
    return scene.clearance(q, human=arm)


def _solve(family: Callable[[float], tuple[Workspace, np.ndarray, np.ndarray | None]], lo: float, hi: float, gap: float):
    """The member of ``family`` (parameter -> workspace, q, arm) whose clearance is ``gap``; clearance(lo) < gap < clearance(hi)."""
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _clearance(*family(mid)) < gap:
            lo = mid
        else:
            hi = mid
    return family(hi)


def _forearm_point() -> np.ndarray:
    frame = UR5E.link_frames(UPRIGHT)[3]  # forearm_link
    return (frame @ np.array([-0.3922 / 2, 0.0, 0.007, 1.0]))[:3]


def _box_family(rpy, direction) -> Callable:
    direction = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    anchor = _forearm_point()

    def family(s: float):
        box = Box("probe", tuple(anchor + s * direction), (0.1, 0.1, 0.1), tuple(rpy))
        return Workspace("contact", obstacles=(TABLE, box), robot=ROBOT), UPRIGHT, None

    return family


def _shape_family(make: Callable[[tuple], object], direction) -> Callable:
    """``make(centre)`` (a cylinder or sphere at ``centre``) moved from the forearm along ``direction``."""
    direction = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    anchor = _forearm_point()

    def family(s: float):
        return Workspace("contact", obstacles=(TABLE, make(tuple(anchor + s * direction))), robot=ROBOT), UPRIGHT, None

    return family


def _joint_family(start: np.ndarray, end: np.ndarray) -> Callable:
    def family(s: float):
        return Workspace("contact", robot=ROBOT), start + s * (end - start), None  # no table: the arm alone

    return family


def _arm_family() -> Callable:
    flange = UR5E.link_frames(UPRIGHT)[7, :3, 3]
    shoulder = flange + np.array([0.0, -0.6, 0.0])
    joints = np.array([shoulder, shoulder + [0, 0.3, 0], shoulder + [0, 0.57, 0], shoulder + [0, 0.76, 0]])
    arm = HumanArm(shoulder=tuple(shoulder))

    def family(s: float):
        return Workspace("contact", obstacles=(TABLE,), human=arm, robot=ROBOT), UPRIGHT, joints + np.array([0.0, -s, 0.0])

    return family


def _tool_family(make: Callable[[tuple], object], local_point, direction) -> Callable:
    """``make(centre)`` moved from a point of the open 2F-85 along ``direction``, both in tool0's frame at :data:`UPRIGHT`."""
    frame = UR5E.link_frames(UPRIGHT)[7]
    anchor = frame[:3, :3] @ np.asarray(local_point, dtype=float) + frame[:3, 3]
    direction = frame[:3, :3] @ (np.asarray(direction, dtype=float) / np.linalg.norm(direction))
    tool = get_tool("robotiq-2f85-open")

    def family(s: float):
        return Workspace("contact", obstacles=(TABLE, make(tuple(anchor + s * direction))), tool=tool, robot=ROBOT), UPRIGHT, None

    return family


def _folded_tool_family() -> Callable:
    """Wrist 2 turning the gripper onto the forearm (the tool against the arm itself, found by a random search), no obstacles."""
    tool = get_tool("robotiq-2f85-open")
    start, end = np.array([-0.129, 2.881, -1.148, -0.615, -3.136, -0.501]), np.array([-0.129, 2.881, -1.148, -0.615, -3.036, -0.501])

    def family(s: float):
        return Workspace("contact", tool=tool, robot=ROBOT), start + s * (end - start), None

    return family


def contact_cases() -> list[Case]:
    """Every family at every gap of :data:`GAPS`."""
    folded = np.array([0.0, -np.pi / 2, 2.6, 0.524, 0.0, 0.0])  # wrist 2 against the upper arm
    families = {
        "box face": (_box_family((0, 0, 0), (1, 0, 0)), 0.05, 0.3),
        "rotated box": (_box_family((0.35, 0.2, 0.5), (1, 0.3, 0)), 0.05, 0.4),
        "box edge": (_box_family((0, 0, np.pi / 4), (1, 0, 0)), 0.05, 0.4),
        "box corner": (_box_family((np.pi / 4, np.arctan(1 / np.sqrt(2)), 0), (1, 0, 0)), 0.05, 0.4),
        "sphere": (_shape_family(lambda c: Sphere("probe", c, 0.05), (1, 0.4, 0.2)), 0.03, 0.4),
        # the upright forearm and an upright cylinder side by side: a line of contact
        "cylinder side": (_shape_family(lambda c: Cylinder("probe", c, 0.05, 0.2), (1, 0, 0)), 0.03, 0.4),
        "cylinder flat face": (_shape_family(lambda c: Cylinder("probe", c, 0.05, 0.2, (0, np.pi / 2, 0)), (1, 0, 0)), 0.05, 0.4),
        "cylinder rim": (_shape_family(lambda c: Cylinder("probe", c, 0.05, 0.2, (0, np.pi / 4, 0)), (1, 0, 0)), 0.05, 0.4),
        "rotated cylinder": (_shape_family(lambda c: Cylinder("probe", c, 0.04, 0.3, (0.35, 0.2, 0.5)), (1, 0.3, 0)), 0.03, 0.4),
        "self (wrist 2 - upper arm)": (_joint_family(folded, replace_joint(folded, 3, -0.524)), 0.0, 1.0),
        "self (elbow folded)": (_joint_family(np.array([0.0, -np.pi / 2, np.pi, 0, 0, 0]), np.array([0.0, -np.pi / 2, 1.5, 0, 0, 0])), 0.0, 1.0),
        # the forearm swung down onto the base housing (found by a random search), the elbow opening
        "base housing": (_joint_family(np.array([0.698, 1.377, 2.623, 2.877, 1.637, -2.859]),
                                       np.array([0.698, 1.377, 2.3, 2.877, 1.637, -2.859])), 0.0, 1.0),
        "worker's hand": (_arm_family(), -0.05, 0.3),
        "tool finger - box face": (_tool_family(lambda c: Box("probe", c, (0.1, 0.1, 0.1)), (0.0545, 0.0, 0.13), (1, 0, 0)), 0.03, 0.4),
        "tool housing - sphere": (_tool_family(lambda c: Sphere("probe", c, 0.03), (0.07, 0.0, 0.05), (1, 0, 0)), 0.0, 0.4),
        "tool - forearm": (_folded_tool_family(), 0.0, 1.0),
    }
    out = []
    for name, (family, lo, hi) in families.items():
        for gap in GAPS:
            workspace, q, human = _solve(family, lo, hi, gap)
            out.append(Case(f"{name}, {gap * 1000:+.0f} mm", workspace, np.asarray(q, dtype=float), human, gap))
    return out


def replace_joint(q: np.ndarray, index: int, value: float) -> np.ndarray:
    out = np.array(q, dtype=float)
    out[index] = value
    return out


__all__ = ["Case", "GAPS", "contact_cases"]
