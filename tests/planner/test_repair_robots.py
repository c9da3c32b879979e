"""The repair for robots other than the UR5e (the UR5 and tests/assets/arm6.urdf, whose joint axes
are not all along z): the compiled penalty equals the torch one and its gradient equals autograd,
projection lowers the penalty, and every state repair accepts is one the pybullet checker accepts."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from conftest import REPO, SHIPPED
from kgp.collision import CollisionChecker
from kgp.human import read_motion_csv
from kgp.planner.repair import Projector, RepairOptions, repair
from kgp.world.workspace import load_workspace
from repair_cases import assert_repaired_or_untouched, near_misses

ARM6 = str(REPO / "tests" / "assets" / "arm6.urdf")
ROBOTS = ["ur5", ARM6]


def worker_cell(robot: str):
    """ws01 with the worker (its arm near the robot) and a cylinder and a ball added, for ``robot``."""
    from kgp.world.workspace import Cylinder, Sphere

    workspace = load_workspace(SHIPPED / "dynamic" / "ws01-worker.yaml")
    workspace = dataclasses.replace(workspace, robot=robot, obstacles=workspace.obstacles + (
        Cylinder("post", (-0.4, -0.35, 0.3), 0.08, 0.6, (0.3, 0.0, 0.0)), Sphere("ball", (0.3, -0.4, 0.45), 0.12)))
    return workspace, read_motion_csv(workspace.human.motion)


@pytest.mark.parametrize("robot", ROBOTS)
def test_compiled_penalty_and_gradient_equal_torch_and_autograd(robot):
    rng = np.random.default_rng(5)
    workspace, motion = worker_cell(robot)
    with CollisionChecker(workspace) as checker:
        projector = Projector(checker, RepairOptions())
        for pose in (None, motion.at(motion.start + 3.0)):
            q = checker.robot.sample(rng, 300)
            value, gradient = projector.penalty_and_gradient(q, pose)
            x = torch.tensor(q, dtype=torch.float64, requires_grad=True)
            expected = projector.penalty(x, pose)
            expected.sum().backward()
            assert (value > 0).sum() > 50
            np.testing.assert_allclose(value, expected.detach().numpy(), rtol=1e-9, atol=1e-15)
            np.testing.assert_allclose(gradient, x.grad.numpy(), rtol=1e-7, atol=1e-12)
            # and autograd's gradient is the penalty's slope: a central difference along it
            step = 1e-6 * gradient / np.maximum(np.linalg.norm(gradient, axis=1, keepdims=True), 1e-300)
            up, _ = projector.penalty_and_gradient(q + step, pose)
            down, _ = projector.penalty_and_gradient(q - step, pose)
            smooth = value > 1e-6
            np.testing.assert_allclose((up - down)[smooth] / 2e-6, np.linalg.norm(gradient, axis=1)[smooth], rtol=1e-3, atol=1e-8)


@pytest.mark.parametrize("robot", ROBOTS)
def test_projection_lowers_the_penalty_and_repair_returns_only_what_pybullet_accepts(robot):
    rng = np.random.default_rng(8)
    workspace, motion = worker_cell(robot)
    with CollisionChecker(workspace, backend="pybullet") as plain:
        checker = plain.with_human(motion.at(motion.start + 7.5))
        projector = Projector(checker, RepairOptions())
        frontiers, proposals = near_misses(checker, rng, 50, clip=True)
        pose = checker.human_joints
        before, _ = projector.penalty_and_gradient(proposals, pose)
        moved = projector.project(proposals, pose)
        after, _ = projector.penalty_and_gradient(moved, pose)
        assert np.all(checker.robot.within_limits(moved))
        hot = before > 0
        assert hot.sum() >= 20 and np.all(after[hot] <= before[hot]) and (after[hot] == 0).mean() > 0.5
        states, ok = repair(checker, projector, frontiers, proposals, np.zeros(len(frontiers), dtype=bool))
        assert ok.sum() >= 10
        assert_repaired_or_untouched(checker, frontiers, states, ok, proposals)
