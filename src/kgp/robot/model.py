"""Robot models: the shipped UR5e (the default) and UR5 from Universal Robots' published DH
parameters and collision capsules, or any 6-axis arm from its URDF (:func:`get_robot`).

Frames. The URDF base frame equals DH frame 0 (z up, the shoulder-pan axis).
URDF link ``i`` (shoulder_link ... wrist_3_link) has the frame
``F_{i-1} @ Rz(q_i)``, where ``F_j`` is DH frame ``j``; ``tool0`` is DH frame 6,
the flange. Standard DH: ``F_i = F_{i-1} @ Rz(q_i) @ Tz(d_i) @ Tx(a_i) @ Rx(alpha_i)``.

At ``q = 0`` the flange (tool0) is at (-0.8172, -0.2329, 0.0628) m.

Forward kinematics is one method, :meth:`Robot.link_frames`, for every robot (the DH product
for the UR robots, the URDF's joint origins and axes otherwise); :meth:`Robot.tool_positions`
and :meth:`Robot.joint_positions` read it. No function here assumes a robot.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from kgp.errors import ConfigurationError
from kgp.robot.chain import SUPPORTED, axis_rotations, chain_of, check_chain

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

#: UR5e and UR5 joint speed [rad/s]: 180 deg/s on every joint (Universal Robots' datasheets).
UR_VELOCITY = math.pi
#: UR5e and UR5 joint acceleration [rad/s^2]: the conservative value of Universal Robots' own
#: MoveIt configuration (ur_description's joint_limits.yaml). The controller allows more.
UR_ACCELERATION = 5.0
#: A URDF carries no acceleration limit: a robot read from one gets this [rad/s^2] (the UR value
#: above, scaled by ``--acceleration-scale``) until its file can say otherwise; its speeds are its own.
URDF_ACCELERATION = UR_ACCELERATION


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


def ur_capsules(*, shoulder_from: float, d1: float, upper_arm_offset: float, forearm_offset: float, a2: float,
                a3: float, d4: float, d5: float, wrist_3_length: float, forearm_radius: float) -> tuple[Capsule, ...]:
    """The eight capsules of a Universal Robots arm, from its DH lengths ``d1, a2, a3, d4, d5`` [m] and where
    its housings sit [m]: the shoulder's vertical capsule from ``shoulder_from`` up, the upper arm and forearm
    tubes ``upper_arm_offset`` and ``forearm_offset`` along the joint-2/3 axes (folded into ``d4`` by DH).
    Radii: shoulder 0.075 m, upper arm and elbow 0.06 m, the forearm ``forearm_radius``, wrists 0.045 m."""
    return (
        Capsule("shoulder_link", (0.0, 0.0, shoulder_from), (0.0, 0.0, d1), 0.075),
        Capsule("shoulder_link", (0.0, 0.0, d1), (0.0, -0.08, d1), 0.075),
        Capsule("upper_arm_link", (0.0, 0.0, upper_arm_offset), (a2, 0.0, upper_arm_offset), 0.06),
        Capsule("forearm_link", (0.0, 0.0, upper_arm_offset), (0.0, 0.0, forearm_offset), 0.06),
        Capsule("forearm_link", (0.0, 0.0, forearm_offset), (a3, 0.0, forearm_offset), forearm_radius),
        Capsule("wrist_1_link", (0.0, 0.0, forearm_offset), (0.0, 0.0, d4), 0.045),
        Capsule("wrist_2_link", (0.0, 0.0, 0.0), (0.0, 0.0, d5), 0.045),
        Capsule("wrist_3_link", (0.0, 0.0, 0.0), (0.0, 0.0, wrist_3_length), 0.045),
    )


#: Capsules enclosing the moving links of a real UR5e (radii from the housings:
#: shoulder 0.075 m, upper arm 0.06 m, forearm 0.05 m, wrists 0.045 m). The
#: upper arm and forearm sit at their real offsets along the joint-2/3 axes
#: (0.138 m and 0.007 m), which the DH model folds into ``d4``.
CAPSULES: tuple[Capsule, ...] = ur_capsules(shoulder_from=0.10, d1=0.1625, upper_arm_offset=0.138, forearm_offset=0.007,
                                            a2=-0.425, a3=-0.3922, d4=0.1333, d5=0.0997, wrist_3_length=0.0546,
                                            forearm_radius=0.05)


# UR5 (CB3) DH parameters [m], [rad] (Universal Robots, the same table).
UR5_DH_D = np.array([0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823])
UR5_DH_A = np.array([0.0, -0.425, -0.39225, 0.0, 0.0, 0.0])
UR5_DH_ALPHA = DH_ALPHA

#: The UR5's base housing. Its shoulder axis is only 0.089 m up, so the static cylinder stops
#: below the shoulder joint (0.05 m); radius 0.07 m, not the e-Series' 0.075 m: the upper-arm
#: capsule (0.13585 m out along the shoulder axis, radius 0.06 m) would pass 0.85 mm from a
#: 0.075 m cylinder at every pose that lowers it, inside pybullet's 1 mm collision margin.
UR5_BASE_SHAPE = Cylinder("base_link", radius=0.07, z0=0.0, z1=0.05)

#: Capsules of the UR5 (CB3). Its joint housings are the e-Series' sizes (base, shoulder and
#: elbow 0.15 m across, wrists 0.09 m, the upper-arm tube 0.12 m), so those radii are the
#: UR5e's: 0.075, 0.06, 0.045 m. The forearm gets 0.045 m, not the UR5e's 0.05 m: the CB3's
#: wrist-1 housing is only d4 - 0.01615 = 0.093 m long, and a 0.05 m forearm capsule would
#: overlap the wrist-2 capsule (0.095 m of radii) at every pose. The upper arm and forearm sit at the
#: CB3's offsets along the joint-2/3 axes, 0.13585 m and 0.13585 - 0.1197 = 0.01615 m
#: (ur_description's ur5 joint origins), which the DH model folds into ``d4``. The shoulder's
#: vertical capsule starts 0.085 m up so that its 0.075 m sphere stays 1 cm above the floor the
#: base stands on (the base cylinder covers the rest).
UR5_CAPSULES: tuple[Capsule, ...] = ur_capsules(shoulder_from=0.085, d1=0.089159, upper_arm_offset=0.13585,
                                                forearm_offset=0.01615, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465,
                                                wrist_3_length=0.0373, forearm_radius=0.045)


def _as_batch(q: np.ndarray) -> tuple[np.ndarray, bool]:
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    q = np.atleast_2d(q)
    if q.shape[-1] != 6:
        raise ConfigurationError(f"a 6-axis configuration has 6 joint values, got shape {q.shape}")
    return q, single


def _fixed_part(i: int, d=DH_D, a=DH_A, alpha=DH_ALPHA) -> np.ndarray:
    """``Tz(d_i) @ Tx(a_i) @ Rx(alpha_i)`` as a 4x4 matrix."""
    ca, sa = np.cos(alpha[i]), np.sin(alpha[i])
    return np.array(
        [
            [1.0, 0.0, 0.0, a[i]],
            [0.0, ca, -sa, 0.0],
            [0.0, sa, ca, d[i]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_fixed(d, a, alpha) -> np.ndarray:
    """The six fixed parts ``Tz(d_i) Tx(a_i) Rx(alpha_i)`` of a DH table, (6, 4, 4)."""
    return np.stack([_fixed_part(i, d, a, alpha) for i in range(6)])


_FIXED = dh_fixed(DH_D, DH_A, DH_ALPHA)


def _root_frames(q: np.ndarray, base) -> tuple[np.ndarray, bool, np.ndarray, np.ndarray]:
    """(q as (B, 6), whether it was one configuration, the link frames (B, 8, 4, 4) to fill, the
    root's frame (B, 4, 4) at ``base`` [m] (default the origin), already in slot 0)."""
    q, single = _as_batch(q)
    batch = q.shape[0]
    out = np.empty((batch, 8, 4, 4))
    current = np.broadcast_to(np.eye(4), (batch, 4, 4)).copy()
    if base is not None:
        current[:, :3, 3] = np.asarray(base, dtype=float)
    out[:, 0] = current
    return q, single, out, current


def _dh_frames(q: np.ndarray, base, fixed: np.ndarray) -> np.ndarray:
    """:meth:`Robot.link_frames` for the DH chain whose fixed parts are ``fixed`` (6, 4, 4)."""
    q, single, out, current = _root_frames(q, base)
    batch = q.shape[0]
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
        current = current @ fixed[i]
    out[:, 7] = current
    return out[0] if single else out


@dataclass(frozen=True)
class Robot:
    """A 6-axis serial arm: joint limits, the URDF that pybullet loads, its kinematics.

    Attributes:
        name: robot identifier stored in every file kgp writes: a shipped name (``ur5e``,
            ``ur5``) or, for a robot read from a file, the URDF's absolute path.
        lower: lower joint limits [rad], shape (6,).
        upper: upper joint limits [rad], shape (6,).
        urdf: the URDF file; empty for a shipped robot (``assets/<name>.urdf``).
        joint_names: the six revolute joints, base to tool.
        link_names: the base link, the child link of each joint, the tool frame (8 names).
        dh: ``(d, a, alpha)`` [m], [m], [rad], 6 each, for a UR-family arm (standard DH,
            URDF link ``i`` = ``F_{i-1} Rz(q_i)``): FK is then the DH product, and
            :mod:`kgp.robot.ik` solves it in closed form. None: FK from the URDF's joints.
        base_shape: the static base cylinder (boxes may rest on it, not swallow it), or None.
        max_velocity: joint speed limits [rad/s], one per joint (NaN: the URDF gives none); timed
            trajectories keep them (:meth:`kgp.trajectory.Limits.of`).
        max_acceleration: joint acceleration limits [rad/s^2], one per joint.

    Every field is given: no robot is assumed (:data:`UR5E` and :data:`UR5` are the shipped values).
    """

    name: str
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    urdf: str
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    dh: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]] | None
    base_shape: Cylinder | None
    max_velocity: tuple[float, ...]
    max_acceleration: tuple[float, ...]

    def __post_init__(self) -> None:
        per_joint = (self.lower, self.upper, self.joint_names, self.max_velocity, self.max_acceleration)
        if len({len(values) for values in per_joint}) != 1 or len(self.link_names) != len(self.lower) + 2:
            raise ConfigurationError(f"robot {self.name!r}: limits, joint names, speeds and accelerations need one value per "
                                     "joint, and the link names one more than the joints at each end")

    @property
    def dof(self) -> int:
        """The number of joints (6 for every robot kgp loads)."""
        return len(self.lower)

    @property
    def shipped(self) -> bool:
        """Whether this is one of kgp's own robots (named, not a path)."""
        return not self.urdf

    @cached_property
    def _fixed(self) -> np.ndarray:
        return dh_fixed(*(np.asarray(v, dtype=float) for v in self.dh))

    @cached_property
    def _chain(self) -> list[tuple[np.ndarray, np.ndarray | None]]:
        """(origin (4, 4), revolute axis (3,) or None for a fixed joint) from the root to the tool."""
        from kgp.geometry.urdf import read_urdf  # numba-free; only robots without DH need it

        return chain_of(read_urdf(self.urdf_path, strict=False), self.link_names[-1])[0]

    def link_frames(self, q: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """World poses of :attr:`link_names` for configurations ``q`` [rad] (6,) or (B, 6):
        (8, 4, 4) or (B, 8, 4, 4); ``base`` [m] (3,) translates them (default origin)."""
        if self.dh is not None:
            return _dh_frames(q, base, self._fixed)
        q, single, out, current = _root_frames(q, base)
        joint = 0
        for origin, axis in self._chain:
            current = current @ origin
            if axis is not None:
                current = current @ axis_rotations(axis, q[:, joint])
                joint += 1
                out[:, joint] = current
        out[:, 7] = current
        return out[0] if single else out

    def tool_positions(self, q: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """Tool-frame positions [m], (B, 3) (or (3,) for one configuration)."""
        return self.link_frames(q, base)[..., 7, :3, 3]

    def joint_positions(self, q: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """The origins of the six joints' child links plus the tool frame [m], (B, 7, 3) (or (7, 3));
        for the UR robots the DH frames' origins."""
        return self.link_frames(q, base)[..., 1:, :3, 3]

    @cached_property
    def lower_array(self) -> np.ndarray:
        return np.asarray(self.lower, dtype=float)

    @cached_property
    def upper_array(self) -> np.ndarray:
        return np.asarray(self.upper, dtype=float)

    @property
    def urdf_path(self) -> Path:
        if self.urdf:
            return Path(self.urdf)
        return Path(str(resources.files("kgp") / "assets" / f"{self.name}.urdf"))

    def within_limits(self, q: np.ndarray) -> np.ndarray:
        """Whether each configuration lies within the joint limits; shape (B,) or ()."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower_array) & (q <= self.upper_array), axis=-1)

    def sample(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform configurations within the limits, shape (n, dof) or (dof,)."""
        size = (self.dof,) if n is None else (n, self.dof)
        return rng.uniform(self.lower_array, self.upper_array, size=size)

    def validate(self, q, what: str = "configuration") -> np.ndarray:
        """Return ``q`` as a float array of shape (dof,), or raise ConfigurationError."""
        try:
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"{what} must be {self.dof} numbers [rad]: {exc}") from None
        if arr.shape != (self.dof,):
            raise ConfigurationError(f"{what} must have {self.dof} joint values, got {arr.size}")
        if not np.all(np.isfinite(arr)):
            raise ConfigurationError(f"{what} has a NaN or infinite joint value")
        if not self.within_limits(arr):
            bad = [i for i in range(self.dof) if not (self.lower[i] <= arr[i] <= self.upper[i])]
            raise ConfigurationError(
                f"{what} is outside the joint limits at {', '.join(self.joint_names[i] for i in bad)} "
                f"(allowed [{self.lower[bad[0]]:.4f}, {self.upper[bad[0]]:.4f}] rad)"
            )
        return arr


UR5E = Robot(name="ur5e", lower=(-np.pi,) * 6, upper=(np.pi,) * 6, urdf="", joint_names=JOINT_NAMES, link_names=LINK_NAMES,
             dh=(tuple(DH_D.tolist()), tuple(DH_A.tolist()), tuple(DH_ALPHA.tolist())), base_shape=BASE_SHAPE,
             max_velocity=(UR_VELOCITY,) * 6, max_acceleration=(UR_ACCELERATION,) * 6)
UR5 = replace(UR5E, name="ur5", dh=(tuple(UR5_DH_D.tolist()), tuple(UR5_DH_A.tolist()), tuple(UR5_DH_ALPHA.tolist())),
              base_shape=UR5_BASE_SHAPE)
#: The shipped robots by name.
SHIPPED: dict[str, Robot] = {"ur5e": UR5E, "ur5": UR5}


@lru_cache(maxsize=32)
def load_urdf_robot(path: str, tool: str = "tool0") -> Robot:
    """A :class:`Robot` read from the URDF at ``path`` (absolute), its tool frame the link ``tool``.

    Raises:
        ConfigurationError: the chain or the shapes are not what kgp supports (:data:`SUPPORTED`).
        FormatError: the file cannot be read or is not a URDF.
    """
    from kgp.geometry.urdf import read_urdf

    model = read_urdf(path, strict=False)
    _, joints = chain_of(model, tool)
    moving = [j for j in joints if j.kind != "fixed"]
    if len(moving) != 6 or any(j.kind != "revolute" for j in moving):
        kinds = ", ".join(j.kind for j in moving) or "none"
        raise ConfigurationError(f"{path}: the chain to {tool!r} has moving joints ({kinds}); supported: {SUPPORTED}")
    others = [j.name for j in model.joints if j.kind != "fixed" and j not in moving]
    if others:
        raise ConfigurationError(f"{path}: joint(s) {', '.join(others)} move but are not on the chain to {tool!r}; "
                                 f"supported: {SUPPORTED}")
    check_chain(model, moving, path)
    links = (model.links[0], *(model.links[j.child] for j in moving), tool)
    return Robot(name=path, lower=tuple(j.lower for j in moving), upper=tuple(j.upper for j in moving), urdf=path,
                 joint_names=tuple(j.name for j in moving), link_names=links, dh=None, base_shape=None,
                 max_velocity=tuple(j.velocity if j.velocity > 0 else math.nan for j in moving),
                 max_acceleration=(URDF_ACCELERATION,) * len(moving))


def get_robot(name: str, relative_to: str | os.PathLike | None = None) -> Robot:
    """The robot called ``name``: a shipped one (``ur5e``, ``ur5``) or the path of a URDF
    (``.urdf``; relative to the folder ``relative_to`` where given), tool frame ``tool0``."""
    if not isinstance(name, str) or not name:
        raise ConfigurationError(f"robot must be a name ({', '.join(SHIPPED)}) or a URDF path, got {name!r}")
    if name in SHIPPED:
        return SHIPPED[name]
    if not name.lower().endswith(".urdf"):
        raise ConfigurationError(f"unknown robot {name!r}; allowed: {', '.join(SHIPPED)} or the path of a .urdf file")
    path = Path(name) if relative_to is None else Path(relative_to) / name
    path = path.expanduser().resolve()
    if not path.is_file():
        raise ConfigurationError(f"robot URDF {str(path)!r} is not a file")
    return load_urdf_robot(str(path))
