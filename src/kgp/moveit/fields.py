"""Reading the fields of MoveIt message YAML: numbers, lists, mappings, quaternions, poses, ``--base``;
every refusal is one :class:`kgp.errors.SceneError` line naming the field.

Vectors and quaternions come in either of two forms: the message's mappings (``{x: 1, y: 2, z: 3}``,
as ``rostopic echo`` prints them) or the lists of the compact YAML that robowflex's serializer
writes and MotionBenchMaker's problem sets use (``[1, 2, 3]``; a quaternion ``[x, y, z, w]``).
Both are read by the same rules (their count, finite numbers, a unit quaternion)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kgp.errors import SceneError, shown
from kgp.files.numbers import as_number
from kgp.world.rotations import quaternion_matrix

#: Largest |norm - 1| of a quaternion taken as unit (then normalised, as MoveIt does); hand-written
#: scenes round 1/sqrt(2) to 4 digits (norm off by 1e-5).
QUATERNION_TOLERANCE = 1e-3


def read_number(value: Any, label: str) -> float:
    number = as_number(value)
    if number is None:
        raise SceneError(f"{label} must be a number, got {shown(value)}")
    if not math.isfinite(number):
        raise SceneError(f"{label} must be finite, got {shown(value)}")
    return number


def read_mapping(value: Any, label: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{label} must be a mapping, got {shown(value)}")
    return value


def read_list(value: Any, label: str) -> list:
    if value is None:
        return []
    if not isinstance(value, list):
        raise SceneError(f"{label} must be a list, got {shown(value)}")
    return value


def read_field(data: dict, key: str, label: str) -> Any:
    if key not in data:
        raise SceneError(f"{label} has no {key!r}")
    return data[key]


def read_components(value: Any, keys: str, label: str) -> np.ndarray:
    """The numbers ``keys`` (``"xyz"``, ``"xyzw"``) of a message mapping, or of a list in that order (the compact
    YAML); each number is named ``<label>.<key>`` in either form."""
    if isinstance(value, list):
        if len(value) != len(keys):
            raise SceneError(f"{label} must be a list of {len(keys)} numbers [{', '.join(keys)}], "
                             f"got {len(value)}: {shown(value)}")
        return np.array([read_number(v, f"{label}.{k}") for k, v in zip(keys, value)])
    if not isinstance(value, dict):
        raise SceneError(f"{label} must be a mapping with {', '.join(keys)} or a list [{', '.join(keys)}], got {shown(value)}")
    return np.array([read_number(read_field(value, k, label), f"{label}.{k}") for k in keys])


def read_rotation(quaternion: Any, label: str) -> np.ndarray:
    """The rotation (3, 3) of a quaternion (``{x, y, z, w}`` or ``[x, y, z, w]``); all zeros is the identity
    (an unset ROS 1 message)."""
    values = read_components(quaternion, "xyzw", label)
    norm = math.hypot(*values)  # no overflow warning for a huge component: the norm is then inf, and refused
    if norm == 0.0:
        return np.eye(3)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise SceneError(f"{label} is not a unit quaternion (norm {norm:.6g}; x, y, z, w must have norm 1)")
    return quaternion_matrix(values / norm)


def read_vector(point: Any, label: str) -> np.ndarray:
    """A point or vector (3,) of ``{x, y, z}`` or ``[x, y, z]``."""
    return read_components(point, "xyz", label)


def transform_matrix(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, translation
    return out


def pose_matrix(pose: Any, label: str) -> np.ndarray:
    """The 4x4 transform of a ``geometry_msgs/Pose`` mapping (``position``, ``orientation``)."""
    pose = read_mapping(pose, label)
    return transform_matrix(read_rotation(read_field(pose, "orientation", label), f"{label}.orientation"),
                      read_vector(read_field(pose, "position", label), f"{label}.position"))


def parse_base(text: str) -> np.ndarray:
    """``--base x,y,z[,qx,qy,qz,qw]`` [m] -> the base frame's pose in the planning frame, (4, 4)."""
    parts = [p for p in str(text).replace(" ", ",").split(",") if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise SceneError(f"--base must be x,y,z or x,y,z,qx,qy,qz,qw (numbers), got {shown(text)}") from None
    if len(values) not in (3, 7) or not all(math.isfinite(v) for v in values):
        raise SceneError(f"--base must be 3 or 7 finite numbers (x,y,z [m], then a quaternion qx,qy,qz,qw), got {shown(text)}")
    rotation = np.eye(3) if len(values) == 3 else read_rotation(dict(zip("xyzw", values[3:])), "--base's quaternion")
    return transform_matrix(rotation, np.array(values[:3]))
