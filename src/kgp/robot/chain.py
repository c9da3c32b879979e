"""The serial chain of a URDF model: its joints from the root link to the tool frame, and
rotations about a joint's axis (the forward kinematics of a robot read from its URDF,
:meth:`kgp.robot.Robot.link_frames`)."""

from __future__ import annotations

import math

import numpy as np

from kgp.errors import ConfigurationError

#: What a robot read from a URDF may be; every refusal of :func:`kgp.robot.load_urdf_robot` says it.
SUPPORTED = ("6 revolute joints with limits from the root link to the tool frame (no other moving joint), "
             "collision shapes sphere, capsule (pybullet's tag), cylinder or box")
#: Largest magnitude of a joint limit [rad]: two turns each way (the UR arms have one, +-2 pi). Wider
#: limits describe no real arm, and every joint-space step count (sampling, densifying) grows with them.
MAX_JOINT_LIMIT_RAD = 4 * math.pi


def axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotations about the unit ``axis`` (3,) by ``angles`` [rad] (B,), as (B, 4, 4) (Rodrigues)."""
    x, y, z = axis
    c, s = np.cos(angles), np.sin(angles)
    t = 1.0 - c
    out = np.zeros((len(angles), 4, 4))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = t * x * x + c, t * x * y - s * z, t * x * z + s * y
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = t * x * y + s * z, t * y * y + c, t * y * z - s * x
    out[:, 2, 0], out[:, 2, 1], out[:, 2, 2] = t * x * z - s * y, t * y * z + s * x, t * z * z + c
    out[:, 3, 3] = 1.0
    return out


def chain_of(model, tool: str) -> tuple[list[tuple[np.ndarray, np.ndarray | None]], list]:
    """The joints from ``model``'s root to the link ``tool``: ([(origin, axis or None)], [Joint])."""
    if tool not in model.links:
        raise ConfigurationError(f"the URDF has no link {tool!r} (the tool frame); supported: {SUPPORTED}")
    by_child = {joint.child: joint for joint in model.joints}
    path, link = [], model.links.index(tool)
    while link in by_child:
        path.append(by_child[link])
        link = by_child[link].parent
    path.reverse()
    chain = []
    for joint in path:
        origin = np.eye(4)
        origin[:3, :3], origin[:3, 3] = joint.rotation, joint.translation
        chain.append((origin, None if joint.kind == "fixed" else joint.axis))
    return chain, path


def check_chain(model, moving: list, path: str) -> None:
    """Refuse what no checker can represent: a joint limit that is not finite, not ``lower < upper``, or
    past :data:`MAX_JOINT_LIMIT_RAD`; a robot whose moving links have no collision shape (every
    configuration would be free). ``moving``: the chain's revolute joints; ``path`` names the URDF."""
    for joint in moving:
        if not (math.isfinite(joint.lower) and math.isfinite(joint.upper) and joint.lower < joint.upper):
            raise ConfigurationError(f"{path}: joint {joint.name!r} needs finite <limit lower upper> with lower < upper")
        if max(abs(joint.lower), abs(joint.upper)) > MAX_JOINT_LIMIT_RAD:
            raise ConfigurationError(f"{path}: joint {joint.name!r} has limits [{joint.lower:.6g}, {joint.upper:.6g}] rad; "
                                     f"each limit must lie in [-4 pi, 4 pi] (two turns each way)")
    moved: set = set()
    for joint in model.joints:  # parents come before their children
        if joint.kind != "fixed" or joint.parent in moved:
            moved.add(joint.child)
    shaped = {c.link for c in model.capsules} | {model.links.index(name) for name, _ in model.others}
    if not shaped & moved:
        raise ConfigurationError(f"{path}: the moving links have no <collision> shapes, so no configuration could "
                                 f"ever collide; give each link its collision geometry (supported: {SUPPORTED})")
