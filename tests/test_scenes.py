"""The scene families: seeded scenes that keep the stow pose free, publish reachable task regions and
draw task-like queries whose goals put the flange in them."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from kgp.collision import CollisionChecker, workspace_stats
from kgp.errors import InputError, WorkspaceError
from kgp.robot import UR5E
from kgp.robot.ik import fk
from kgp.sampling.task_queries import check_queries, is_task_query, task_pair
from kgp.scenes import FAMILIES, Mount, make_workspace
from kgp.world.regions import STOW, TaskRegion
from kgp.world.workspace import Workspace

SEEDS = (0, 11, 23)


def _inside(region: TaskRegion, point, slack: float = 1e-6) -> bool:
    c, s = math.cos(region.yaw), math.sin(region.yaw)
    d = np.asarray(point) - np.asarray(region.center)
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
    return bool(np.all(np.abs(local) <= np.asarray(region.size) / 2 + slack))


@pytest.mark.parametrize("family", FAMILIES)
def test_a_family_keeps_the_stow_pose_free_and_leaves_free_space(family):
    for seed in SEEDS:
        workspace = make_workspace(family, seed)
        assert workspace.tasks and workspace.format == "kgp-workspace/3"
        with CollisionChecker(workspace) as checker:
            assert checker.is_valid(np.asarray(STOW)), (family, seed, checker.contacts(np.asarray(STOW)))
            stats = workspace_stats(checker, np.random.default_rng(seed), 400, 0)
        assert stats.free_fraction > 0.15, (family, seed, stats.free_fraction)


@pytest.mark.parametrize("family", FAMILIES)
def test_task_queries_start_near_stow_or_in_a_region_and_end_in_one(family):
    workspace = make_workspace(family, 5)
    rng = np.random.default_rng(3)
    with CollisionChecker(workspace) as checker:
        for _ in range(4):
            start, goal = task_pair(checker, rng)
            assert checker.is_valid(start) and checker.is_valid(goal) and not checker.is_motion_valid(start, goal)
            flange = fk(goal, UR5E)[:3, 3]
            assert any(_inside(region, flange) for region in workspace.tasks)
            near_stow = np.max(np.abs(start - np.asarray(STOW))) < 1.2
            assert near_stow or any(_inside(region, fk(start, UR5E)[:3, 3]) for region in workspace.tasks)


def test_a_region_samples_poses_inside_it_within_its_tilt():
    region = TaskRegion("r", (0.5, 0.1, 0.2), (0.2, 0.1, 0.05), (0.0, 0.0, -2.0), yaw=0.7, tilt=0.3)
    assert region.approach == (0.0, 0.0, -1.0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        pose = region.sample_pose(rng)
        assert _inside(region, pose[:3, 3])
        rotation = pose[:3, :3]
        assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) and np.linalg.det(rotation) > 0
        assert rotation[:, 2] @ np.asarray(region.approach) >= math.cos(0.3) - 1e-9


def test_mounts_are_parameters():
    assert Mount.parse("pedestal:0.6") == Mount("pedestal", 0.6)
    table = make_workspace("bin", 4, mount="table")
    names = {o.name for o in table.obstacles}
    assert "table" in names and "pedestal" not in names
    high = make_workspace("shelf", 4, mount=Mount("pedestal", 1.2))
    floor = next(o for o in high.obstacles if o.name == "floor")
    assert floor.center[2] == pytest.approx(-1.225)
    with pytest.raises(InputError, match="fixed mount"):
        make_workspace("disassembly", 0, mount="table")
    with pytest.raises(InputError, match="unknown mount"):
        Mount.parse("wall")


def test_query_modes():
    assert [is_task_query("mixed", i) for i in range(4)] == [False, True, False, True]
    assert is_task_query("task", 0) and not is_task_query("uniform", 1)
    with pytest.raises(InputError, match="allowed: uniform, task, mixed"):
        check_queries("random")
    with pytest.raises(InputError, match="has none"):
        check_queries("task", [make_workspace("disassembly", 0)])


def test_task_regions_in_yaml_are_validated():
    good = make_workspace("table", 1).to_dict()
    assert Workspace.from_dict(yaml.safe_load(yaml.safe_dump(good))) == make_workspace("table", 1)
    bad = yaml.safe_load(yaml.safe_dump(good))
    bad["tasks"][0]["approach"] = [0, 0, 0]
    with pytest.raises(WorkspaceError, match="approach must be a non-zero direction"):
        Workspace.from_dict(bad)
    bad["tasks"][0] = {"name": "x", "center": [0, 0, 0]}
    with pytest.raises(WorkspaceError, match="missing key"):
        Workspace.from_dict(bad)
    old = yaml.safe_load(yaml.safe_dump(good))
    old["format"] = "kgp-workspace/1"
    with pytest.raises(WorkspaceError, match="unknown key"):
        Workspace.from_dict(old)
