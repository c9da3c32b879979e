"""Pose goals: ``kgp plan --goal-pose/--start-pose`` and :mod:`kgp.planner.poses`."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.cli import _run
from kgp.collision import CollisionChecker
from kgp.errors import PoseError
from kgp.planner.pathfile import read_path
from kgp.planner.poses import by_distance, pose_configurations, pose_queries
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.robot import UR5E
from kgp.robot.ik import Pose, fk, ik, pose_error
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace

WS01 = SHIPPED / "train" / "ws01.yaml"


def text(pose: Pose) -> str:
    return ",".join(repr(v) for v in pose.position + pose.rotation_vector)


def test_100_random_reachable_poses_are_planned_to_exactly():
    """Every pose of a reachable configuration plans (nearest solution first, then the
    others, as ``--ik all``) and the path ends where the pose says: 0.1 mm / 1 mrad."""
    rng = np.random.default_rng(5)
    planner = make_planner("rrtconnect")
    with CollisionChecker(load_workspace(WS01)) as checker:
        roadmap = Roadmap(checker, RoadmapConfig(nodes=600, seed=1))
        for i in range(100):
            start, reachable = random_query(checker, rng, roadmap=roadmap)
            pose = Pose.from_matrix(fk(reachable, UR5E))
            pairs = pose_queries(checker, start, pose, rng)
            # the first goal is the valid solution nearest the start; all start at the start
            valid = pose_configurations(checker, pose)
            assert np.array_equal(pairs[0][1], by_distance(valid, start)[0])
            assert all(np.array_equal(s, start) for s, _ in pairs) and len(pairs) == len(valid)
            assert any(np.abs(g - reachable).max() <= 1e-9 for _, g in pairs)
            for q_start, q_goal in pairs:
                result = planner.plan(checker, q_start, q_goal, time_limit=1.0, seed=i)
                if result.success:
                    break
            assert result.success, i
            position, angle = pose_error(fk(result.waypoints[-1], UR5E), pose.matrix())
            assert position <= 1e-4 and angle <= 1e-3, (i, position, angle)
            assert checker.is_path_valid(result.waypoints)


def test_refusals_say_why(make_checker):
    checker = make_checker(load_workspace(WS01))
    with pytest.raises(PoseError, match="out of reach"):
        pose_configurations(checker, Pose((1.5, 0.0, 0.3), (0.0, 0.0, 0.0)), "--goal-pose")
    with pytest.raises(PoseError, match="every one of its 8 joint solutions is in collision"):
        pose_configurations(checker, Pose((0.4, 0.3, -0.1), (np.pi, 0.0, 0.0)), "--goal-pose")  # under the table

    class Narrow:
        """The same checker, on a UR5e whose shoulder pan is limited to [-0.1, 0.1] rad."""

        robot = replace(UR5E, lower=(-0.1,) + (-np.pi,) * 5, upper=(0.1,) + (np.pi,) * 5)
        workspace = checker.workspace  # its tool, if any, decides what the pose aims
        is_valid_batch = staticmethod(checker.is_valid_batch)
        contacts = staticmethod(checker.contacts)

    pose = Pose((0.0, 0.5, 0.4), (np.pi, 0.0, 0.0))  # needs the shoulder turned about a quarter turn
    assert len(ik(pose, UR5E)) > 0
    with pytest.raises(PoseError, match="within the joint limits"):
        pose_configurations(Narrow(), pose, "--goal-pose")


def test_both_ends_as_poses_pair_every_valid_solution_nearest_first(make_checker):
    checker = make_checker(load_workspace(WS01))
    a, b = Pose((0.4, 0.3, 0.4), (np.pi, 0.0, 0.0)), Pose((0.3, -0.35, 0.35), (0.0, np.pi, 0.0))
    pairs = pose_queries(checker, a, b, np.random.default_rng(0))
    assert len(pairs) == len(pose_configurations(checker, a)) * len(pose_configurations(checker, b))
    gaps = [np.linalg.norm(s - g) for s, g in pairs]
    assert gaps == sorted(gaps)
    random_start = pose_queries(checker, None, b, np.random.default_rng(0))
    assert all(checker.is_valid(s) for s, _ in random_start)


def test_cli_plans_to_a_pose_and_refuses_bad_ones_with_one_line(tmp_path, capsys):
    rng = np.random.default_rng(11)
    with CollisionChecker(load_workspace(WS01)) as checker:
        start, goal = random_query(checker, rng)
    pose = Pose.from_matrix(fk(goal, UR5E))
    out = tmp_path / "path.json"
    start_text = ",".join(repr(float(v)) for v in start)
    assert _run(["plan", "-w", str(WS01), "--planner", "rrtconnect", "--start", start_text, "--goal-pose", text(pose),
                 "--out", str(out), "--ik", "all"]) == 0, capsys.readouterr().err
    waypoints = read_path(out)["waypoints"]
    assert np.array_equal(waypoints[0], start)
    assert max(pose_error(fk(waypoints[-1], UR5E), pose.matrix())) <= 1e-9
    capsys.readouterr()
    inside_table = text(Pose((0.4, 0.3, -0.1), (np.pi, 0.0, 0.0)))
    for args, needle in (
        (["--goal-pose", "1.5,0,0.3,0,0,0"], "--goal-pose is out of reach"),
        (["--goal-pose", inside_table], "in collision"),
        (["--start-pose", inside_table], "--start-pose: every one"),
        (["--goal-pose", "1,2,3"], "6 numbers"),
        (["--goal-pose", text(pose), "--goal", start_text], "not both"),
        (["--goal-pose", text(pose), "--ik", "some"], "--ik must be"),
    ):
        assert _run(["plan", "-w", str(WS01), "--planner", "rrtconnect", *args]) == 2, args
        err = capsys.readouterr().err.strip()
        assert needle in err and len(err.splitlines()) == 1, (args, err)
