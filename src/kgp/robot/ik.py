"""Closed-form inverse kinematics of a UR-family arm (the UR5e, the UR5; the robot is always given), from
the robot's DH parameters (:attr:`kgp.robot.Robot.dh`).

Poses are of ``tool0`` (DH frame 6, the flange) in the robot base frame (DH frame 0):
the frames Universal Robots' controller and teach pendant use, with no TCP offset.
On the pendant that frame is "Base"; in ur_description it is ``base``, not ``base_link``
(which is turned by pi about z). A workspace's ``base`` offset is not part of a pose.

The solution follows the UR arm's structure (Hawkins, "Analytic inverse kinematics for
the Universal Robots UR-5/UR-10 arms", 2013): joints 2-4 have parallel axes, so

* the wrist-2 origin ``p5 = p6 - d6 z6`` lies ``d4`` along the shoulder's horizontal
  axis ``z1 = (sin q1, -cos q1, 0)``: two shoulder angles ``q1``;
* the flange's offset along ``z1`` is ``d4 + d6 cos q5``: two wrist angles ``q5``;
* ``z1`` seen from the flange is ``(sin q5 cos q6, -sin q5 sin q6, cos q5)``: ``q6``
  (free at the wrist singularity ``sin q5 = 0``: one member of that family is returned);
* what is left is a planar two-link arm (elbow up / down) and the wrist-1 angle.

Up to 8 solutions; each angle is wrapped into [-pi, pi] and, where the joint limits
allow, its 2 pi-equivalents are added. A few Gauss-Newton steps polish each solution to
machine precision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import product

import numpy as np

from kgp.errors import PoseError
from kgp.robot.model import Robot

#: A solution whose forward kinematics misses the pose by more than this [m] or [rad]
#: is dropped (only near the edge of the workspace, where acos/asin arguments are clipped).
FK_TOLERANCE = 1e-7
#: |sin q5| below this is the wrist singularity, where q6 is free.
SINGULAR = 1e-10
#: Solutions closer than this [rad] in every joint are the same solution.
DUPLICATE = 1e-9
#: Largest |x|, |y|, |z| of a pose [m]: a workspace's coordinate bound (kgp.world.obstacles); an arm reaches ~1 m.
MAX_POSE_COORDINATE_M = 100.0
#: Longest rotation vector [rad]: the pendant shows angles in [0, pi]; a full turn is allowed, not more
#: (sin and cos of a huge angle are noise, and 1e300 overflowed the rotation matrix).
MAX_ROTATION_ANGLE = 2.0 * math.pi


def rotation_matrix(rotation_vector) -> np.ndarray:
    """Rotation matrix (3, 3) of an axis-angle rotation vector [rad] (axis times angle)."""
    r = np.asarray(rotation_vector, dtype=float)
    angle = float(np.linalg.norm(r))
    if angle < 1e-12:
        k = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        return np.eye(3) + k
    x, y, z = r / angle
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def rotation_vector(matrix) -> np.ndarray:
    """Axis-angle rotation vector (3,) [rad], angle in [0, pi], of a rotation matrix (3, 3)."""
    m = np.asarray(matrix, dtype=float)
    cos_angle = float(np.clip((np.trace(m) - 1.0) / 2.0, -1.0, 1.0))
    axis_sin = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]]) / 2.0  # axis * sin(angle)
    sin_angle = float(np.linalg.norm(axis_sin))
    angle = math.atan2(sin_angle, cos_angle)
    if sin_angle > 1e-6:
        return axis_sin / sin_angle * angle
    if cos_angle > 0.0:  # near identity: the first-order term is exact enough
        return axis_sin
    # near a half turn the axis comes from the symmetric part: (m + m^T) / 2 = cos I + (1 - cos) a a^T
    outer = ((m + m.T) / 2.0 - cos_angle * np.eye(3)) / (1.0 - cos_angle)
    column = int(np.argmax(np.diag(outer)))
    axis = outer[:, column] / math.sqrt(outer[column, column])
    axis /= np.linalg.norm(axis)
    if axis @ axis_sin < 0.0:
        axis = -axis
    return axis * angle


@dataclass(frozen=True)
class Pose:
    """A pose of ``tool0`` in the robot base frame.

    Attributes:
        position: (x, y, z) [m].
        rotation_vector: (rx, ry, rz) [rad], the axis-angle vector the UR teach pendant shows.
    """

    position: tuple[float, float, float]
    rotation_vector: tuple[float, float, float]

    def __post_init__(self) -> None:
        for name in ("position", "rotation_vector"):
            value = tuple(float(v) for v in getattr(self, name))
            if len(value) != 3 or not all(math.isfinite(v) for v in value):
                raise PoseError(f"a pose's {name} must be 3 finite numbers, got {value}")
            object.__setattr__(self, name, value)
        if max(abs(v) for v in self.position) > MAX_POSE_COORDINATE_M:
            raise PoseError(f"a pose's position must be within {MAX_POSE_COORDINATE_M:g} m of the base on each axis, "
                            f"got {', '.join(f'{v:.6g}' for v in self.position)}")
        if math.hypot(*self.rotation_vector) > MAX_ROTATION_ANGLE:
            raise PoseError(f"a pose's rotation vector (axis times angle [rad]) may turn at most 2 pi, got a length of "
                            f"{math.hypot(*self.rotation_vector):.6g}")

    @classmethod
    def from_text(cls, text: str, what: str = "pose") -> Pose:
        """``"x,y,z,rx,ry,rz"`` [m, rad] -> Pose."""
        parts = [p for p in str(text).replace(" ", ",").split(",") if p]
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise PoseError(f"{what} must be 6 comma-separated numbers x,y,z [m],rx,ry,rz [rad], got {text[:80]!r}") from None
        if len(values) != 6:
            raise PoseError(f"{what} must be 6 numbers x,y,z [m],rx,ry,rz [rad], got {len(values)}")
        if not all(math.isfinite(v) for v in values):
            raise PoseError(f"{what} has a NaN or infinite number")
        try:
            return cls(tuple(values[:3]), tuple(values[3:]))
        except PoseError as exc:
            raise PoseError(f"{what}: {exc}") from None

    @classmethod
    def from_matrix(cls, matrix) -> Pose:
        m = np.asarray(matrix, dtype=float)
        return cls(tuple(m[:3, 3]), tuple(rotation_vector(m[:3, :3])))

    def matrix(self) -> np.ndarray:
        """Homogeneous transform (4, 4)."""
        out = np.eye(4)
        out[:3, :3] = rotation_matrix(self.rotation_vector)
        out[:3, 3] = self.position
        return out


def fk(q, robot: Robot) -> np.ndarray:
    """Pose of tool0 in the base frame, (4, 4) (or (B, 4, 4) for (B, 6) configurations [rad])."""
    return robot.link_frames(q)[..., 7, :, :]


def _table(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(d, a, alpha)`` of ``robot``; a robot without a UR-family DH table has no closed form here."""
    if robot.dh is None:
        raise PoseError(f"tool poses need the closed-form IK of a UR-family arm (ur5e, ur5); robot {robot.name!r} "
                        "is read from a URDF without DH parameters: give joint configurations")
    return tuple(np.asarray(v, dtype=float) for v in robot.dh)


def pose_error(a, b) -> tuple[float, float]:
    """(position distance [m], rotation angle [rad]) between two poses (4, 4)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    position = float(np.linalg.norm(a[:3, 3] - b[:3, 3]))
    cos_angle = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0
    relative = a[:3, :3].T @ b[:3, :3]
    sin_angle = np.linalg.norm([relative[2, 1] - relative[1, 2], relative[0, 2] - relative[2, 0], relative[1, 0] - relative[0, 1]]) / 2.0
    return position, float(math.atan2(sin_angle, cos_angle))


def _dh(i: int, theta: float, table) -> np.ndarray:
    """DH transform of joint ``i`` at angle ``theta``: Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    DH_D, DH_A, DH_ALPHA = table  # noqa: N806 - the DH table's names, as the robot module spells them
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(DH_ALPHA[i]), math.sin(DH_ALPHA[i])
    return np.array([
        [ct, -st * ca, st * sa, DH_A[i] * ct],
        [st, ct * ca, -ct * sa, DH_A[i] * st],
        [0.0, sa, ca, DH_D[i]],
        [0.0, 0.0, 0.0, 1.0],
    ])


def _inverse(t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def _acos(x: float) -> float | None:
    """acos of ``x``, with |x| up to 1 + 1e-9 clipped (rounding); None beyond (no solution)."""
    if abs(x) > 1.0 + 1e-9:
        return None
    return math.acos(min(1.0, max(-1.0, x)))


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _planar(target: np.ndarray, q1: float, q5: float, q6: float, table) -> tuple[float, float, float, np.ndarray]:
    """(x, y, cos q3, T14) of the planar arm left once q1, q5, q6 are fixed."""
    a2, a3 = table[1][1], table[1][2]
    t14 = _inverse(_dh(0, q1, table)) @ target @ _inverse(_dh(4, q5, table) @ _dh(5, q6, table))
    x, y = t14[0, 3], t14[1, 3]
    return x, y, (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3), t14


def _branches(target: np.ndarray, table) -> list[list[float]]:
    """All analytic solutions [rad], each angle in [-pi, pi), before limits."""
    d4, d6 = table[0][3], table[0][5]
    a2, a3 = table[1][1], table[1][2]
    rotation, p6 = target[:3, :3], target[:3, 3]
    p5 = p6 - d6 * rotation[:, 2]
    radius = math.hypot(p5[0], p5[1])
    if radius < abs(d4) * (1.0 - 1e-12):
        return []  # the wrist is inside the shoulder's offset cylinder
    psi = math.atan2(p5[1], p5[0])
    alpha = math.asin(min(1.0, d4 / radius))
    out = []
    for q1 in {_wrap(psi + alpha), _wrap(psi + math.pi - alpha)}:
        s1, c1 = math.sin(q1), math.cos(q1)
        acos5 = _acos((p6[0] * s1 - p6[1] * c1 - d4) / d6)
        if acos5 is None:
            continue
        for q5 in {acos5, -acos5}:
            s5 = math.sin(q5)
            if abs(s5) >= SINGULAR:
                z1 = rotation.T @ np.array([s1, -c1, 0.0])  # the shoulder axis in the flange frame
                q6 = math.atan2(-z1[1] / s5, z1[0] / s5)
            else:
                # Wrist singularity: the flange axis is parallel to joints 2-4, and q6 trades
                # against q2 + q3 + q4 along a whole family of solutions. Take the member
                # whose elbow is farthest from straight or folded (smallest |cos q3|).
                q6 = min(np.linspace(-math.pi, math.pi, 360, endpoint=False),
                         key=lambda v: abs(_planar(target, q1, q5, float(v), table)[2]))
            x, y, cos3, t14 = _planar(target, q1, q5, float(q6), table)
            acos3 = _acos(cos3)
            if acos3 is None:
                continue
            for q3 in {acos3, -acos3}:
                q2 = math.atan2(y, x) - math.atan2(a3 * math.sin(q3), a2 + a3 * math.cos(q3))
                # t14's rotation is Rz(q2 + q3 + q4) Rx(pi/2); its first column gives the sum
                q234 = math.atan2(t14[1, 0], t14[0, 0])
                q4 = q234 - q2 - q3
                q = _polish(np.array([q1, q2, q3, q4, q5, float(q6)]), target, table)
                out.append([_wrap(v) for v in q])
    return out


def _fk(q, table) -> np.ndarray:
    """:func:`fk` of one configuration, (4, 4): the DH chain, without the batch machinery."""
    out = _dh(0, q[0], table)
    for i in range(1, 6):
        out = out @ _dh(i, q[i], table)
    return out


def _residual(q: np.ndarray, target: np.ndarray, table) -> np.ndarray:
    """(position error [m], rotation error as a rotation vector [rad]) of ``fk(q)``, (6,)."""
    current = _fk(q, table)
    return np.concatenate([current[:3, 3] - target[:3, 3], rotation_vector(current[:3, :3] @ target[:3, :3].T)])


def _polish(q: np.ndarray, target: np.ndarray, table, steps: int = 3) -> np.ndarray:
    """A few Gauss-Newton steps on the closed-form solution: they take it to machine
    precision where the closed form loses digits (near the wrist singularity or a
    straight elbow, where an angle comes from a nearly flat acos or atan2)."""
    for _ in range(steps):
        error = _residual(q, target, table)
        if np.abs(error).max() < 1e-12:  # the closed form's usual accuracy: nothing to gain
            break
        h = 1e-7
        jacobian = np.stack([(_residual(q + h * np.eye(6)[j], target, table) - error) / h for j in range(6)], axis=1)
        step = np.linalg.lstsq(jacobian, -error, rcond=1e-10)[0]
        if np.abs(step).max() > 1e-3:  # not a refinement: keep the closed form
            break
        better = q + step
        if np.abs(_residual(better, target, table)).max() >= np.abs(error).max():
            break
        q = better
    return q


def ik(pose, robot: Robot, lower=None, upper=None) -> np.ndarray:
    """Every joint configuration [rad] that puts tool0 at ``pose``.

    Args:
        pose: a :class:`Pose` or a homogeneous transform (4, 4), tool0 in the base frame.
        robot: a UR-family arm (its :attr:`~kgp.robot.Robot.dh`); PoseError for one without.
        lower, upper: joint limits [rad], (6,) each (default: the robot's).
            Each analytic angle and its 2 pi-equivalents within them are returned.

    Returns:
        (K, 6), K = 0 when the pose is out of reach or no solution is within the limits;
        up to 8 for limits of one turn, more where a joint's limits span more than 2 pi
        (or a solution sits exactly on a +-pi limit). Every row's forward kinematics
        matches ``pose`` within 1e-7 m / rad.
    """
    target = pose.matrix() if isinstance(pose, Pose) else np.asarray(pose, dtype=float)
    if target.shape != (4, 4) or not np.all(np.isfinite(target)):
        raise PoseError(f"a pose must be a Pose or a finite 4x4 transform, got shape {target.shape}")
    table = _table(robot)
    lower = robot.lower_array if lower is None else np.asarray(lower, dtype=float)
    upper = robot.upper_array if upper is None else np.asarray(upper, dtype=float)
    kept: list[np.ndarray] = []
    for branch in map(np.array, _branches(target, table)):
        # 2 pi-equivalents share the forward kinematics: check and de-duplicate the branch once
        if any(np.max(np.abs(branch - other)) < DUPLICATE for other in kept):
            continue
        position, angle = pose_error(_fk(branch, table), target)
        if position <= FK_TOLERANCE and angle <= FK_TOLERANCE:
            kept.append(branch)
    solutions = []
    for branch in kept:
        choices = []
        for angle, lo, hi in zip(branch, lower, upper):
            turns = range(math.floor((lo - angle) / (2 * math.pi)), math.ceil((hi - angle) / (2 * math.pi)) + 1)
            choices.append([v for v in (angle + 2 * math.pi * k for k in turns) if lo <= v <= hi])
        solutions.extend(product(*choices))
    return np.array(solutions).reshape(-1, 6)


def ik_unlimited(pose, robot: Robot) -> np.ndarray:
    """The analytic solutions [rad] with every angle in [-pi, pi), ignoring joint limits: (K, 6), K <= 8."""
    full = np.full(6, math.pi)
    return ik(pose, robot, -full, np.nextafter(full, 0.0))
