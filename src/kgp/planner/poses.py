"""Pose queries: a start and/or goal given as a tool pose becomes joint configurations to plan between."""

from __future__ import annotations

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import PoseError
from kgp.planner.queries import random_query
from kgp.robot.ik import Pose, ik, ik_unlimited
from kgp.world.tool import flange_pose


def pose_configurations(checker: CollisionChecker, pose: Pose, what: str = "pose") -> np.ndarray:
    """The inverse-kinematics solutions of ``pose`` that are within the joint limits and
    collision-free in the checker's workspace, (K, 6) [rad], K >= 1. With a tool on the flange
    (the workspace's ``tool``) the pose is the TCP's, else tool0's.

    Raises:
        PoseError: the pose is out of reach, none of its solutions is within the
            limits, or every one is in collision (the line says which).
    """
    robot, tool = checker.robot, checker.workspace.tool
    pose = flange_pose(pose.matrix(), tool)
    unlimited = ik_unlimited(pose, robot)
    if len(unlimited) == 0:
        aimed = "tool0" if tool is None else f"the TCP of {tool.name}"
        raise PoseError(f"{what} is out of reach: no {robot.name} joint configuration puts {aimed} there")
    within = ik(pose, robot)
    if len(within) == 0:
        raise PoseError(f"{what}: none of its {len(unlimited)} joint solutions is within the joint limits")
    valid = within[checker.is_valid_batch(within)]
    if len(valid) == 0:
        touching = sorted({f"{a}-{b}" for q in within for a, b, _ in checker.contacts(q)})
        raise PoseError(f"{what}: every one of its {len(within)} joint solutions is in collision ({', '.join(touching) or '?'})")
    return valid


def by_distance(candidates: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``candidates`` (K, 6) sorted by joint-space distance [rad] to ``reference`` (6,), nearest first."""
    candidates = np.asarray(candidates, dtype=float).reshape(-1, 6)
    order = np.argsort(np.linalg.norm(candidates - reference, axis=1), kind="stable")
    return candidates[order]


def pose_queries(checker: CollisionChecker, start, goal, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """Start/goal configuration pairs [rad] to try, best first.

    ``start`` and ``goal`` are each a configuration (6,) [rad], a :class:`~kgp.robot.ik.Pose` of
    tool0 in the robot base frame, or None (random, as ``kgp plan --start random``).
    Pairs are ordered by joint-space distance between their ends: the first pair's goal is
    the valid solution closest to the start. A random end is drawn against the nearest
    candidate of the other end (a random start against the pose solution nearest the zero
    configuration), then the candidates are ordered by distance to it.
    """
    def candidates(end, what):
        if end is None:
            return None
        if isinstance(end, Pose):
            return pose_configurations(checker, end, what)
        return np.asarray(end, dtype=float).reshape(1, 6)

    starts, goals = candidates(start, "--start-pose"), candidates(goal, "--goal-pose")
    if starts is None and goals is None:
        return [random_query(checker, rng)]
    if starts is None:
        drawn, _ = random_query(checker, rng, goal=by_distance(goals, np.zeros(6))[0])
        starts = drawn.reshape(1, 6)
    elif goals is None:
        _, drawn = random_query(checker, rng, start=by_distance(starts, np.zeros(6))[0])
        goals = drawn.reshape(1, 6)
    pairs = [(s, g) for s in starts for g in goals]
    pairs.sort(key=lambda pair: float(np.linalg.norm(pair[0] - pair[1])))
    return pairs
