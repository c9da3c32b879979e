"""The worker's arm as pybullet bodies: three static capsules, moved onto a pose (4, 3) [m]
(the collision checker's pybullet backend, the renders)."""

from __future__ import annotations

import math

import numpy as np

from kgp.errors import MotionError
from kgp.world.arm import HumanArm


def _segment_frames(joints) -> tuple[list, list]:
    """Centres (3, 3) and quaternions (3, 4) (x, y, z, w) that turn a capsule along +z onto each segment.

    Plain floats, not numpy: for three segments this is ~10x faster, and it
    runs once per collision check against a moving arm.
    """
    points = joints.tolist() if isinstance(joints, np.ndarray) else [list(map(float, j)) for j in joints]
    centers, quats = [], []
    for (ax, ay, az), (bx, by, bz) in zip(points[:-1], points[1:]):
        dx, dy, dz = bx - ax, by - ay, bz - az
        n = math.sqrt(dx * dx + dy * dy + dz * dz) or 1.0
        dx, dy, dz = dx / n, dy / n, dz / n
        # Half-way between +z and d: axis z x d = (-dy, dx, 0), w = 1 + z.d, normalised.
        qx, qy, qw = -dy, dx, 1.0 + dz
        m = math.sqrt(qx * qx + qy * qy + qw * qw)
        quats.append([qx / m, qy / m, 0.0, qw / m] if m > 1e-9 else [1.0, 0.0, 0.0, 0.0])
        centers.append([(ax + bx) / 2, (ay + by) / 2, (az + bz) / 2])
    return centers, quats


def add_arm(client: int, arm: HumanArm, joints=None, rgba=None, collision: bool = True) -> tuple[int, int, int]:
    """Create the arm's three capsule bodies (upper arm, forearm, hand) in pybullet ``client``.

    Static bodies (mass 0) of the arm's lengths and radii; with ``rgba`` they
    also get a visual, with ``collision=False`` only that. They start at
    ``joints`` (4, 3) [m], by default the arm hanging straight down.
    Returns the body ids, in segment order.
    """
    from kgp.backends.quiet import import_pybullet

    p = import_pybullet()
    bodies = []
    for length, radius in zip(arm.lengths, arm.radii):
        shape = p.createCollisionShape(p.GEOM_CAPSULE, radius=float(radius), height=float(length), physicsClientId=client) if collision else -1
        visual = -1
        if rgba is not None:
            visual = p.createVisualShape(p.GEOM_CAPSULE, radius=float(radius), length=float(length), rgbaColor=list(rgba), physicsClientId=client)
        bodies.append(p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual, physicsClientId=client))
    ids = (bodies[0], bodies[1], bodies[2])
    if joints is None:
        joints = np.asarray(arm.shoulder) - np.outer([0.0, *np.cumsum(arm.lengths)], [0.0, 0.0, 1.0])
    set_arm_pose(client, ids, joints)
    return ids


def set_arm_pose(client: int, bodies: tuple[int, int, int], joints) -> None:
    """Move the capsule bodies from :func:`add_arm` onto joints (4, 3) [m].

    Each capsule keeps its own length; with joints whose segment lengths
    differ (interpolated samples), each is centred on its segment.
    """
    from kgp.backends.quiet import import_pybullet

    p = import_pybullet()
    if np.shape(joints) != (4, 3):
        raise MotionError(f"arm joints must have shape (4, 3), got {np.shape(joints)}")
    centers, quats = _segment_frames(joints)
    for body, center, quat in zip(bodies, centers, quats):
        p.resetBasePositionAndOrientation(body, center, quat, physicsClientId=client)
