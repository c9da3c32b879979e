"""The robot: a value every stage is handed (issue #24), its kinematics and its shipped models.

- :mod:`kgp.robot.model`: :class:`Robot` (joint limits, speeds, the URDF pybullet loads, forward
  kinematics for any robot), the shipped UR5e and UR5 (:data:`SHIPPED`) with their DH parameters and
  collision capsules, :func:`get_robot` (a shipped name or a URDF path) and :func:`load_urdf_robot`.
- :mod:`kgp.robot.chain`: a URDF's kinematic chain (the joints from the root to the tool frame, their
  axes) and what kgp supports of it.
- :mod:`kgp.robot.ik`: closed-form inverse kinematics of a UR-family arm, tool poses (:class:`~kgp.robot.ik.Pose`).

The names below are :mod:`kgp.robot.model`'s, the ones every stage uses; :mod:`kgp.robot.ik` is imported
as itself (it is not needed to plan in joint space).
"""

from kgp.robot.model import (
    BASE_SHAPE,
    CAPSULES,
    DH_A,
    DH_ALPHA,
    DH_D,
    JOINT_NAMES,
    LINK_NAMES,
    SHIPPED,
    UR5,
    UR5_BASE_SHAPE,
    UR5_CAPSULES,
    UR5E,
    UR_ACCELERATION,
    UR_VELOCITY,
    URDF_ACCELERATION,
    Capsule,
    Robot,
    get_robot,
    load_urdf_robot,
)

__all__ = [
    "BASE_SHAPE", "CAPSULES", "DH_A", "DH_ALPHA", "DH_D", "JOINT_NAMES", "LINK_NAMES", "SHIPPED", "UR5", "UR5E",
    "UR5_BASE_SHAPE", "UR5_CAPSULES", "URDF_ACCELERATION", "UR_ACCELERATION", "UR_VELOCITY", "Capsule", "Robot",
    "get_robot", "load_urdf_robot",
]
