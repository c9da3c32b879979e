"""Closed-form UR5e inverse kinematics against kgp's forward kinematics, on random configurations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kgp.errors import PoseError
from kgp.robot import UR5E
from kgp.robot.ik import Pose, fk, ik, ik_unlimited, pose_error, rotation_matrix, rotation_vector


def max_pose_error(q: np.ndarray, target: np.ndarray) -> float:
    return max(pose_error(fk(q, UR5E), target))


def test_every_fk_pose_is_solved_and_the_set_holds_the_original(rng):
    counts = np.zeros(9, dtype=int)
    for q in UR5E.sample(rng, 2000):
        target = fk(q, UR5E)
        solutions = ik(target, UR5E)
        assert 1 <= len(solutions) <= 8
        counts[len(solutions)] += 1
        assert np.all(UR5E.within_limits(solutions))
        assert np.abs(solutions - q).max(axis=1).min() <= 1e-9  # the original is one of them
        assert all(max(pose_error(frame, target)) <= 1e-9 for frame in fk(solutions, UR5E))
        # no two solutions are the same configuration
        gaps = np.abs(solutions[:, None] - solutions[None]).max(axis=-1) + np.eye(len(solutions)) * 9
        assert gaps.min() > 1e-9
    assert counts[8] > 1000  # most poses of the arm have all eight


def test_fk_of_a_solution_matches_kgps_tool_positions(rng):
    q = UR5E.sample(rng, 50)
    assert np.allclose(fk(q, UR5E)[:, :3, 3], UR5E.tool_positions(q), atol=1e-15)
    assert np.allclose(fk(np.zeros(6), UR5E)[:3, 3], [-0.8172, -0.2329, 0.0628], atol=1e-12)


def test_wider_limits_add_the_two_pi_equivalents(rng):
    lower, upper = np.full(6, -2 * np.pi), np.full(6, 2 * np.pi)
    for q in rng.uniform(lower, upper, (20, 6)):
        target = fk(q, UR5E)
        solutions = ik(target, UR5E, lower, upper)
        assert len(solutions) == 2**6 * len(ik_unlimited(target, UR5E))  # every angle has one equivalent in the range
        assert np.abs(solutions - q).max(axis=1).min() <= 1e-9
        assert all(max_pose_error(s, target) <= 1e-9 for s in solutions)


def test_a_limit_on_one_joint_keeps_only_solutions_inside_it(rng):
    lower, upper = UR5E.lower_array.copy(), UR5E.upper_array.copy()
    lower[0], upper[0] = -0.5, 0.5
    for q in UR5E.sample(rng, 50):
        solutions = ik(fk(q, UR5E), UR5E, lower, upper)
        assert np.all((solutions[:, 0] >= -0.5) & (solutions[:, 0] <= 0.5))
        unlimited = ik_unlimited(fk(q, UR5E), UR5E)
        assert len(solutions) == int(np.sum(np.abs(unlimited[:, 0]) <= 0.5))


@pytest.mark.parametrize("joint, value", [(4, 0.0), (4, np.pi), (2, 0.0), (2, 1e-7), (4, 1e-9)])
def test_singular_configurations_still_solve_their_pose(rng, joint, value):
    """Wrist singularity (q5 = 0, pi: q6 free) and a straight elbow (q3 = 0: the edge of reach)."""
    for q in UR5E.sample(rng, 30):
        q[joint] = value
        target = fk(q, UR5E)
        solutions = ik(target, UR5E)
        assert len(solutions) >= 1
        assert all(max_pose_error(s, target) <= 1e-7 for s in solutions)


def test_unreachable_poses_have_no_solution():
    far = np.eye(4)
    far[:3, 3] = [1.2, 0.3, 0.4]  # beyond a2 + a3 + the wrist
    assert ik(far, UR5E).shape == (0, 6)
    inside = np.eye(4)
    inside[:3, 3] = [0.0, 0.05, 0.3]  # the wrist inside the shoulder's d4 offset cylinder
    inside[:3, :3] = rotation_matrix([0.0, 0.0, 0.0])
    assert ik(inside, UR5E).shape == (0, 6)


def test_rotation_vectors_round_trip_including_half_turns(rng):
    axes = rng.normal(size=(2000, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, np.pi, 1990), [0.0, 1e-10, 1e-7, np.pi - 1e-9, np.pi - 1e-7, np.pi, np.pi, 1.0, 2.0, 3.0]])
    for axis, angle in zip(axes, angles):
        r = axis * angle
        matrix = rotation_matrix(r)
        assert np.allclose(matrix @ matrix.T, np.eye(3), atol=1e-14) and np.linalg.det(matrix) == pytest.approx(1.0)
        back = rotation_vector(matrix)
        assert np.linalg.norm(back) <= np.pi + 1e-12
        assert np.abs(rotation_matrix(back) - matrix).max() <= 1e-9
    # the pendant's convention: rotation about z by 90 degrees
    assert np.allclose(rotation_matrix([0, 0, np.pi / 2]) @ [1, 0, 0], [0, 1, 0])


def test_pose_text_and_matrix_round_trip(rng):
    q = UR5E.sample(rng)
    pose = Pose.from_matrix(fk(q, UR5E))
    again = Pose.from_text(",".join(repr(v) for v in pose.position + pose.rotation_vector))
    assert max(pose_error(again.matrix(), fk(q, UR5E))) <= 1e-12
    assert np.abs(ik(again, UR5E) - q).max(axis=1).min() <= 1e-9


@pytest.mark.parametrize("text, needle", [
    ("1,2,3", "6 numbers"), ("a,b,c,d,e,f", "comma-separated"), ("0,0,0,0,0,nan", "NaN"), ("0,0,inf,0,0,0", "NaN"),
])
def test_bad_pose_text_is_refused(text, needle):
    with pytest.raises(PoseError, match=needle):
        Pose.from_text(text, "--goal-pose")


def test_bad_transforms_are_refused():
    with pytest.raises(PoseError):
        ik(np.eye(3), UR5E)
    with pytest.raises(PoseError):
        ik(np.full((4, 4), math.nan), UR5E)
