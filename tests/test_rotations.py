"""kgp.world.rotations: quaternions to matrices to fixed-axis roll/pitch/yaw and back, on seeded random samples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kgp.world.rotations import matrix_rpy, quaternion_matrix, quaternion_rpy, rpy_matrix


def random_quaternions(n: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_quaternion_matrix_equals_scipys_and_is_a_rotation():
    for q in random_quaternions(500, 1):
        m = quaternion_matrix(q)
        assert np.abs(m - Rotation.from_quat(q).as_matrix()).max() < 1e-12  # scipy: (x, y, z, w) too
        assert np.abs(m @ m.T - np.eye(3)).max() < 1e-12 and abs(np.linalg.det(m) - 1) < 1e-12


def test_rpy_of_random_quaternions_rebuilds_the_rotation():
    for q in random_quaternions(2000, 2):
        roll, pitch, yaw = quaternion_rpy(q)
        assert -math.pi / 2 <= pitch <= math.pi / 2 and abs(roll) <= math.pi and abs(yaw) <= math.pi
        assert np.abs(rpy_matrix((roll, pitch, yaw)) - quaternion_matrix(q)).max() < 1e-12


def test_rpy_round_trips_inside_its_range():
    rng = np.random.default_rng(3)
    for _ in range(1000):
        rpy = (rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi))
        assert np.abs(np.subtract(matrix_rpy(rpy_matrix(rpy)), rpy)).max() < 1e-9


@pytest.mark.parametrize("offset", [0.0, 1e-15, 1e-12, 1e-9, 1e-6, -1e-9, -1e-6])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_gimbal_lock_and_its_neighbourhood_rebuild_the_rotation(sign, offset):
    rng = np.random.default_rng(4)
    for _ in range(200):
        rpy = (rng.uniform(-math.pi, math.pi), sign * (math.pi / 2 - abs(offset)), rng.uniform(-math.pi, math.pi))
        m = rpy_matrix(rpy)
        assert np.abs(rpy_matrix(matrix_rpy(m)) - m).max() < 1e-12
        # the same rotation through a quaternion (scipy's), as the scene importer meets it
        q = Rotation.from_matrix(m).as_quat()
        assert np.abs(rpy_matrix(quaternion_rpy(q)) - quaternion_matrix(q)).max() < 1e-12


def test_quarter_turns_about_each_axis():
    s = math.sqrt(0.5)
    for q, rpy in (((s, 0, 0, s), (math.pi / 2, 0, 0)), ((0, s, 0, s), (0, math.pi / 2, 0)), ((0, 0, s, s), (0, 0, math.pi / 2))):
        assert np.abs(np.subtract(quaternion_rpy(q), rpy)).max() < 1e-12
