"""The UR5e: kinematics from Universal Robots' published DH parameters, and its
collision capsules.

Frames. The URDF base frame equals DH frame 0 (z up, the shoulder-pan axis).
URDF link ``i`` (shoulder_link ... wrist_3_link) has the frame
``F_{i-1} @ Rz(q_i)``, where ``F_j`` is DH frame ``j``; ``tool0`` is DH frame 6,
the flange. Standard DH: ``F_i = F_{i-1} @ Rz(q_i) @ Tz(d_i) @ Tx(a_i) @ Rx(alpha_i)``.

At ``q = 0`` the flange (tool0) is at (-0.8172, -0.2329, 0.0628) m.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from kgp.errors import ConfigurationError

#: Joint names as in Universal Robots' own description.
JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
#: URDF links in chain order; ``LINK_NAMES[i + 1]`` is the child of joint ``i``.
LINK_NAMES: tuple[str, ...] = (
    "base_link",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
    "tool0",
)

# UR5e DH parameters [m], [rad] (Universal Robots, "DH parameters for calculations
# of kinematics and dynamics").
DH_D = np.array([0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996])
DH_A = np.array([0.0, -0.425, -0.3922, 0.0, 0.0, 0.0])
DH_ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])


@dataclass(frozen=True)
class Capsule:
    """A collision capsule fixed to a robot link.

    ``p0`` and ``p1`` are the ends of its axis in the link frame [m]; the
    capsule is every point within ``radius`` [m] of that segment.
    """

    link: str
    p0: tuple[float, float, float]
    p1: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class Cylinder:
    """A collision cylinder along the link frame's z axis, from ``z0`` to ``z1`` [m]."""

    link: str
    radius: float
    z0: float
    z1: float


#: The base housing. It never moves, so it is only checked against the arm itself.
BASE_SHAPE = Cylinder("base_link", radius=0.075, z0=0.0, z1=0.09)

#: Capsules enclosing the moving links of a real UR5e (radii from the housings:
#: shoulder 0.075 m, upper arm 0.06 m, forearm 0.05 m, wrists 0.045 m). The
#: upper arm and forearm sit at their real offsets along the joint-2/3 axes
#: (0.138 m and 0.007 m), which the DH model folds into ``d4``.
CAPSULES: tuple[Capsule, ...] = (
    Capsule("shoulder_link", (0.0, 0.0, 0.10), (0.0, 0.0, 0.1625), 0.075),
    Capsule("shoulder_link", (0.0, 0.0, 0.1625), (0.0, -0.08, 0.1625), 0.075),
    Capsule("upper_arm_link", (0.0, 0.0, 0.138), (-0.425, 0.0, 0.138), 0.06),
    Capsule("forearm_link", (0.0, 0.0, 0.138), (0.0, 0.0, 0.007), 0.06),
    Capsule("forearm_link", (0.0, 0.0, 0.007), (-0.3922, 0.0, 0.007), 0.05),
    Capsule("wrist_1_link", (0.0, 0.0, 0.007), (0.0, 0.0, 0.1333), 0.045),
    Capsule("wrist_2_link", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0997), 0.045),
    Capsule("wrist_3_link", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0546), 0.045),
)


def _as_batch(q: np.ndarray) -> tuple[np.ndarray, bool]:
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    q = np.atleast_2d(q)
    if q.shape[-1] != 6:
        raise ConfigurationError(f"a UR5e configuration has 6 joint values, got shape {q.shape}")
    return q, single


def _fixed_part(i: int) -> np.ndarray:
    """``Tz(d_i) @ Tx(a_i) @ Rx(alpha_i)`` as a 4x4 matrix."""
    ca, sa = np.cos(DH_ALPHA[i]), np.sin(DH_ALPHA[i])
    return np.array(
        [
            [1.0, 0.0, 0.0, DH_A[i]],
            [0.0, ca, -sa, 0.0],
            [0.0, sa, ca, DH_D[i]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


_FIXED = np.stack([_fixed_part(i) for i in range(6)])


def link_frames(q: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
    """World poses of every URDF link for a batch of configurations.

    Args:
        q: joint values [rad], shape (6,) or (B, 6).
        base: robot base position in the world [m], shape (3,); default origin.

    Returns:
        Homogeneous transforms, shape (B, 8, 4, 4) (or (8, 4, 4) for one
        configuration), in the order of :data:`LINK_NAMES`.
    """
    q, single = _as_batch(q)
    batch = q.shape[0]
    out = np.empty((batch, 8, 4, 4))
    current = np.broadcast_to(np.eye(4), (batch, 4, 4)).copy()
    if base is not None:
        current[:, :3, 3] = np.asarray(base, dtype=float)
    out[:, 0] = current
    c, s = np.cos(q), np.sin(q)
    for i in range(6):
        rz = np.zeros((batch, 4, 4))
        rz[:, 0, 0] = c[:, i]
        rz[:, 0, 1] = -s[:, i]
        rz[:, 1, 0] = s[:, i]
        rz[:, 1, 1] = c[:, i]
        rz[:, 2, 2] = 1.0
        rz[:, 3, 3] = 1.0
        current = current @ rz
        out[:, i + 1] = current
        current = current @ _FIXED[i]
    out[:, 7] = current
    return out[0] if single else out


def tool_positions(q: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
    """Flange (tool0) positions [m], shape (B, 3) (or (3,) for one configuration)."""
    frames = link_frames(q, base)
    return frames[..., 7, :3, 3]


def joint_positions(q: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
    """Positions of the six joint axes' DH origins plus the flange [m], shape (B, 7, 3)."""
    frames = link_frames(q, base)
    return frames[..., 1:, :3, 3]


@dataclass(frozen=True)
class Robot:
    """A serial arm: joint limits, the URDF that pybullet loads, its capsules.

    Attributes:
        name: robot identifier stored in every file kgp writes.
        lower: lower joint limits [rad], shape (6,).
        upper: upper joint limits [rad], shape (6,).
    """

    name: str = "ur5e"
    lower: tuple[float, ...] = (-np.pi,) * 6
    upper: tuple[float, ...] = (np.pi,) * 6

    @property
    def dof(self) -> int:
        return 6

    @cached_property
    def lower_array(self) -> np.ndarray:
        return np.asarray(self.lower, dtype=float)

    @cached_property
    def upper_array(self) -> np.ndarray:
        return np.asarray(self.upper, dtype=float)

    @property
    def urdf_path(self) -> Path:
        return Path(str(resources.files("kgp") / "assets" / f"{self.name}.urdf"))

    def within_limits(self, q: np.ndarray) -> np.ndarray:
        """Whether each configuration lies within the joint limits; shape (B,) or ()."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower_array) & (q <= self.upper_array), axis=-1)

    def sample(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform configurations within the limits, shape (n, 6) or (6,)."""
        size = (6,) if n is None else (n, 6)
        return rng.uniform(self.lower_array, self.upper_array, size=size)

    def validate(self, q, what: str = "configuration") -> np.ndarray:
        """Return ``q`` as a float array of shape (6,), or raise ConfigurationError."""
        try:
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"{what} must be 6 numbers [rad]: {exc}") from None
        if arr.shape != (6,):
            raise ConfigurationError(f"{what} must have 6 joint values, got {arr.size}")
        if not np.all(np.isfinite(arr)):
            raise ConfigurationError(f"{what} has a NaN or infinite joint value")
        if not self.within_limits(arr):
            bad = [JOINT_NAMES[i] for i in range(6) if not (self.lower[i] <= arr[i] <= self.upper[i])]
            raise ConfigurationError(
                f"{what} is outside the joint limits at {', '.join(bad)} "
                f"(allowed [{self.lower[0]:.4f}, {self.upper[0]:.4f}] rad)"
            )
        return arr


UR5E = Robot()


def get_robot(name: str) -> Robot:
    """The robot model called ``name``; only ``ur5e`` is known."""
    if name != "ur5e":
        raise ConfigurationError(f"unknown robot {name!r}; allowed: ur5e")
    return UR5E
