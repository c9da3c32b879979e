"""A tool on the flange in both backends (kgp.backends.model): the same answers on seeded random configurations,
configurations where only the tool collides refused by both, a path the bare arm may take refused with the
gripper, the tool in the compiled kernels' packed scene, and allowed link pairs not checked."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.agreement import compare
from kgp.robot import UR5E
from kgp.scenes import TABLE
from kgp.world.rotations import matrix_rpy
from kgp.world.tool import get_tool
from kgp.world.workspace import Box, Workspace

#: An elbow-up pose whose flange points sideways, and a small tab where the open 2F-85's finger is there.
POSE = np.array([0.0, -1.0, 1.2, -0.2, 1.5708, 0.0])


def tab_workspace(tool: str | None) -> Workspace:
    frame = UR5E.link_frames(POSE)[7]
    tip = frame[:3, :3] @ np.array([0.0545, 0.0, 0.13]) + frame[:3, 3]
    tab = Box("tab", tuple(tip), (0.06, 0.06, 0.01), matrix_rpy(frame[:3, :3]))
    return Workspace("tab", obstacles=(tab,), tool=None if tool is None else get_tool(tool), robot="ur5e")


def sweep() -> np.ndarray:
    """The shoulder turned +-0.5 rad about :data:`POSE`: the finger passes through the tab half way."""
    a, b = POSE.copy(), POSE.copy()
    a[0], b[0] = -0.5, 0.5
    return np.stack([a, b])


@pytest.mark.parametrize("tool", ["robotiq-2f85-open", "ft300-2f85-open", "vacuum-cup"])
def test_both_backends_agree_with_a_tool_and_refuse_where_only_the_tool_collides(tool, make_checker):
    shelf = Box("shelf", (0.45, 0.0, 0.35), (0.35, 0.8, 0.02))
    armed = Workspace("cell", obstacles=(TABLE, shelf), tool=get_tool(tool), robot="ur5e")
    bare = Workspace("cell", obstacles=(TABLE, shelf), robot="ur5e")
    qs = make_checker(bare).robot.sample(np.random.default_rng(22), 1500)
    fast, bullet = make_checker(armed), make_checker(armed, backend="pybullet")
    result = compare(fast, bullet, qs)
    assert result.outside == 0 and result.differing <= 3, [(d.kind, d.exact, d.q.tolist()) for d in result.differences]
    only_tool = make_checker(bare).is_valid_batch(qs) & ~fast.is_valid_batch(qs)
    assert only_tool.sum() > 20  # the tool hits the table, the shelf or the arm where the bare arm is free
    assert not bullet.is_valid_batch(qs[only_tool]).any()
    touched = {other for q in qs[only_tool][:40] for link, other, _ in fast.contacts(q) if link == "tool0"}
    touched |= {link for q in qs[only_tool][:40] for link, other, _ in fast.contacts(q) if other == "tool0"}
    assert touched & {"table", "shelf"} and touched & {"upper_arm_link", "forearm_link", "base_link", "shoulder_link"}
    assert not touched & {"wrist_3_link"}  # the link it is bolted to is not checked


@pytest.mark.parametrize("backend,motion_check", [("fast", "sampled"), ("fast", "certified"), ("pybullet", "sampled")])
def test_a_path_free_for_the_bare_arm_is_refused_when_the_gripper_goes_through_the_tab(backend, motion_check, make_checker):
    path = sweep()
    bare = make_checker(tab_workspace(None), backend=backend, motion_check=motion_check)
    armed = make_checker(tab_workspace("robotiq-2f85-open"), backend=backend, motion_check=motion_check)
    assert bare.is_path_valid(path) and bare.is_valid(POSE)
    assert armed.is_valid(path[0]) and armed.is_valid(path[1]) and not armed.is_valid(POSE)
    assert not armed.is_path_valid(path)


def test_the_packed_scene_of_the_compiled_planners_carries_the_tool(make_checker):
    from kgp.geometry import kernels

    bare, armed = make_checker(tab_workspace(None)), make_checker(tab_workspace("robotiq-2f85-open"))
    capsules = armed.kernel_scene()[3]
    assert len(capsules) == len(bare.kernel_scene()[3]) + len(get_tool("robotiq-2f85-open").capsules())
    limits = np.stack([armed.robot.lower, armed.robot.upper]).astype(float)
    assert kernels.valid_one(POSE, limits, *bare.kernel_scene()) == 1
    assert kernels.valid_one(POSE, limits, *armed.kernel_scene()) == -1
    assert len(armed.kernel_levers()) == len(capsules)


def test_allowed_pairs_are_not_checked_in_either_backend(make_checker):
    rng = np.random.default_rng(3)
    bare = make_checker(Workspace("arm", robot="ur5e"))
    qs = bare.robot.sample(rng, 400)
    hits = [(q, {tuple(sorted((a, b))) for a, b, _ in bare.contacts(q)}) for q in qs[~bare.is_valid_batch(qs)]]
    q, pairs = next((q, pairs) for q, pairs in hits if len(pairs) == 1)
    allowed = Workspace("arm", allowed_collisions=tuple(pairs), robot="ur5e")
    for backend in ("fast", "pybullet"):
        checker = make_checker(allowed, backend=backend)
        assert checker.is_valid(q) and checker.contacts(q) == []
        others = [p for p, found in hits if not found <= pairs][:20]
        assert not checker.is_valid_batch(np.array(others)).any()  # the other pairs still are


@pytest.mark.parametrize("name", ["rrtconnect-fast", "rrtconnect"])
def test_a_planner_goes_around_the_tab_with_the_gripper_and_its_path_is_valid_with_it(name, make_checker):
    from kgp.planner.registry import make_planner

    start, goal = sweep()
    armed = make_checker(tab_workspace("robotiq-2f85-open"))
    result = make_planner(name).plan(armed, start, goal, time_limit=5.0, seed=2)
    assert result.success and len(result.waypoints) > 2  # not the straight sweep, which the finger cuts
    for backend in ("fast", "pybullet"):
        assert make_checker(tab_workspace("robotiq-2f85-open"), backend=backend).is_path_valid(result.waypoints)
