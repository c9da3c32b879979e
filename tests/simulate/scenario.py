"""The constructed case of the simulation tests: the worker's hand moves into the middle of the
robot's straight path just when the robot gets there.

The robot swings its shoulder pan through 2 rad in front of the worker
(joint speed 1 rad/s: 2 s); the hand starts from rest over the table at
0.2 s and lies on the robot's wrist-at-mid-swing at 0.8 s, when the robot,
following its straight plan blindly, arrives there.
"""

from __future__ import annotations

import numpy as np

from kgp.human import HumanArm, HumanMotion, arm_poses, minimum_jerk
from kgp.robot import UR5E
from kgp.scenes import TABLE
from kgp.world.workspace import Workspace

ARM = HumanArm(shoulder=(0.0, 0.85, 0.45))
WORKSPACE = Workspace(name="crossing", obstacles=(TABLE,), human=ARM, robot="ur5e")
START = np.array([-np.pi / 2 - 1.0, -1.3, 1.6, -1.87, -1.57, 0.0])
GOAL = START + np.array([2.0, 0.0, 0.0, 0.0, 0.0, 0.0])
REST = np.array([0.25, 0.80, 0.05])  # the hand over the table, clear of the swing
REACH = UR5E.joint_positions((START + GOAL) / 2, WORKSPACE.base)[4]  # the robot's wrist at mid-swing


def crossing_motion(leave_at: float | None = None, duration: float = 8.0) -> HumanMotion:
    """The hand reaches into the swing (0.2 -> 0.8 s), stays, and goes back (0.6 s) at ``leave_at``, if given."""
    t = np.arange(0.0, duration, 1 / 30)
    s = minimum_jerk((t - 0.2) / 0.6)
    if leave_at is not None:
        s = s - minimum_jerk((t - leave_at) / 0.6)
    hands = REST + s[:, None] * (REACH - REST)
    return HumanMotion(t, arm_poses(ARM, hands, np.radians(25.0), np.array([0.0, -1.0, 0.0])))
