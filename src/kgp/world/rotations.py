"""Rotations shared by the workspace (box poses) and the URDF reader (joint and shape origins)."""

from __future__ import annotations

import math

import numpy as np


def rpy_matrix(rpy) -> np.ndarray:
    """Rotation matrix of fixed-axis roll, pitch, yaw [rad] (URDF's convention): ``Rz(y) @ Ry(p) @ Rx(r)``, (3, 3)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def quaternion_matrix(quaternion) -> np.ndarray:
    """Rotation matrix (3, 3) of the unit quaternion ``(x, y, z, w)`` (ROS's order, scalar last)."""
    x, y, z, w = (float(v) for v in quaternion)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


#: cos(pitch) below which :func:`matrix_rpy` calls the rotation gimbal-locked (yaw set to 0); the
#: rebuilt matrix then differs from the given one by at most this much.
GIMBAL_LOCK = 1e-14


def matrix_rpy(rotation) -> tuple[float, float, float]:
    """Fixed-axis roll, pitch, yaw [rad] of a rotation matrix (3, 3): the inverse of :func:`rpy_matrix`.

    Pitch lies in [-pi/2, pi/2], roll and yaw in [-pi, pi]. Yaw comes from the first column;
    roll then from ``Rz(yaw)^T R``, whose entries stay of order one, so that the result
    rebuilds the matrix to rounding even at and near gimbal lock (pitch = +-pi/2, where
    only roll -+ yaw is defined: yaw is then 0 where cos(pitch) < :data:`GIMBAL_LOCK`).
    """
    m = np.asarray(rotation, dtype=float)
    cos_pitch = math.hypot(m[0, 0], m[1, 0])
    pitch = math.atan2(-m[2, 0], cos_pitch)
    # at lock the first column's x and y are rounding noise: yaw 0, so that a quarter turn about y reads (0, pi/2, 0)
    yaw = 0.0 if cos_pitch < GIMBAL_LOCK else math.atan2(m[1, 0], m[0, 0])
    cy, sy = math.cos(yaw), math.sin(yaw)
    roll = math.atan2(sy * m[0, 2] - cy * m[1, 2], cy * m[1, 1] - sy * m[0, 1])
    return (roll, pitch, yaw)


def quaternion_rpy(quaternion) -> tuple[float, float, float]:
    """Fixed-axis roll, pitch, yaw [rad] of the unit quaternion ``(x, y, z, w)``."""
    return matrix_rpy(quaternion_matrix(quaternion))
