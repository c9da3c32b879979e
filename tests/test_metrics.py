"""Path metrics: densification and the flange path length."""

from __future__ import annotations

import numpy as np

from kgp.robot import UR5E
from kgp.robot.metrics import densify, ee_path_length, joint_path_length


def test_densify_keeps_waypoints_and_bounds_steps(rng):
    for _ in range(50):
        path = UR5E.sample(rng, int(rng.integers(2, 6)))
        dense = densify(path, 0.01)
        assert np.max(np.abs(np.diff(dense, axis=0))) <= 0.01 + 1e-12
        for waypoint in path:
            assert np.min(np.max(np.abs(dense - waypoint), axis=1)) == 0.0


def test_ee_length_bounds(rng):
    for _ in range(30):
        path = UR5E.sample(rng, 3)
        length = ee_path_length(path, robot=UR5E)
        ends = UR5E.tool_positions(path[[0, -1]])
        assert length >= np.linalg.norm(ends[1] - ends[0]) - 1e-9
        # the flange is at most ~1.0 m from the shoulder axis: each joint radian moves it <= ~1.1 m
        assert length <= 1.2 * np.sum(np.abs(np.diff(path, axis=0))) + 1e-9


def test_ee_length_of_a_pure_wrist_3_turn_is_zero():
    q0 = np.zeros(6)
    q1 = np.array([0, 0, 0, 0, 0, 2.0])
    assert ee_path_length([q0, q1], robot=UR5E) < 1e-9


def test_ee_length_of_a_shoulder_pan_is_an_arc():
    q0 = np.zeros(6)
    q1 = np.array([1.0, 0, 0, 0, 0, 0])
    radius = np.hypot(*UR5E.tool_positions(q0)[:2])
    assert abs(ee_path_length([q0, q1], resolution=0.001, robot=UR5E) - radius * 1.0) < 1e-5


def test_joint_path_length(rng):
    path = UR5E.sample(rng, 4)
    expected = sum(np.linalg.norm(b - a) for a, b in zip(path[:-1], path[1:]))
    assert abs(joint_path_length(path) - expected) < 1e-12
    assert joint_path_length(path[:1]) == 0.0
