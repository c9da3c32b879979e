"""Path metrics used by every stage: the paper's end-effector path cost and joint length."""

from __future__ import annotations

import numpy as np

from kgp.robot import Robot

#: Joint step [rad] at which paths are densified before measuring their flange length.
METRIC_RESOLUTION = 0.01


def densify(path: np.ndarray, resolution: float = METRIC_RESOLUTION) -> np.ndarray:
    """Insert states so consecutive ones differ by at most ``resolution`` [rad] in every joint.

    Args:
        path: waypoints [rad], shape (N, 6), N >= 1.

    Returns:
        The densified path, shape (M, 6), M >= N, containing every original waypoint exactly.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path.copy()
    deltas = np.diff(path, axis=0)
    steps = np.maximum(1, np.ceil(np.max(np.abs(deltas), axis=1) / resolution - 1e-9)).astype(int)
    pieces = [path[:1]]
    for start, end, delta, n in zip(path[:-1], path[1:], deltas, steps):
        t = (np.arange(1, n + 1) / n)[:, None]
        piece = start + t * delta
        piece[-1] = end  # the waypoint itself, bit for bit
        pieces.append(piece)
    return np.concatenate(pieces)


def joint_path_length(path: np.ndarray) -> float:
    """Sum of Euclidean joint-space segment lengths [rad] of ``path`` (N, 6)."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0


def ee_path_length(path: np.ndarray, base=None, resolution: float = METRIC_RESOLUTION, *, robot: Robot) -> float:
    """Length [m] of the flange (tool0) trace along ``path`` (N, DoF), densified at ``resolution``;
    ``robot`` gives the kinematics.

    This is the paper's "path cost": straight joint-space segments move the
    flange along curves, so the path is densified before the polyline length
    of the flange positions is summed.
    """
    dense = densify(path, resolution)
    if len(dense) < 2:
        return 0.0
    points = robot.tool_positions(dense, base)
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
