"""The clearance spheres with a tool (kgp.learning.clearance.sphere_model(robot, tool)): the tool's capsules covered on the
tool frame, and the neural planners' repair projecting the gripper, not only the arm, out of an obstacle."""

from __future__ import annotations

import numpy as np
import torch

from backends.test_tool_backends import POSE, tab_workspace
from kgp.learning.clearance import sphere_centres, sphere_model
from kgp.planner.repair import Projector, RepairOptions
from kgp.robot import UR5E
from kgp.world.tool import get_tool


def test_the_tool_spheres_ride_on_tool0_inside_its_capsules():
    tool = get_tool("ft300-2f85-open")
    bare, armed = sphere_model("ur5e"), sphere_model("ur5e", tool)
    extra = len(armed.radii) - len(bare.radii)
    assert extra > 0 and len(armed.pair_i) > len(bare.pair_i)
    q = np.random.default_rng(4).uniform(-3, 3, (16, 6))
    centres = sphere_centres(torch.as_tensor(q), robot=armed).numpy()[:, -extra:]
    frames = UR5E.link_frames(q)[:, 7]
    local = np.einsum("bji,bpj->bpi", frames[:, :3, :3], centres - frames[:, None, :3, 3])  # in tool0's frame
    for point, radius in zip(local.reshape(-1, 3), np.tile(armed.radii[-extra:], len(q))):
        assert any(np.linalg.norm(point - (p0 + np.clip((point - p0) @ (p1 - p0) / max((p1 - p0) @ (p1 - p0), 1e-300), 0, 1)
                                           * (p1 - p0))) + radius <= r + 1e-9 for p0, p1, r in tool.capsules())


def test_repair_pushes_the_gripper_out_of_the_tab(make_checker):
    checker = make_checker(tab_workspace("robotiq-2f85-open"))
    assert not checker.is_valid(POSE)
    moved = Projector(checker, RepairOptions()).project(POSE[None])[0]
    assert checker.is_valid(moved) and np.abs(moved - POSE).max() < 0.2
