"""A timed trajectory keeps the limits of the path's robot (issue #24, item 3): the UR robots' datasheet
values, a URDF robot's own ``<limit velocity>``; ``kgp trajectory`` reads them from the robot the path
was planned for, never the UR5e's for another arm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import REPO
from kgp.cli import _run
from kgp.collision import CollisionChecker
from kgp.errors import TrajectoryError
from kgp.planner.pathfile import write_path
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.robot import UR5, UR5E, URDF_ACCELERATION, get_robot
from kgp.trajectory import Limits, time_parameterise
from kgp.trajectory.export import read_trajectory_csv
from kgp.world.workspace import Box, Workspace, save_workspace

ARM6 = REPO / "tests" / "assets" / "arm6.urdf"  # every joint: <limit velocity="3">


def test_the_ur_robots_keep_their_datasheet_limits():
    assert Limits.of(UR5E) == Limits.ur5e() and Limits.of(UR5) == Limits.ur5e()
    assert Limits.of(UR5E).velocity == (math.pi,) * 6 and Limits.of(UR5E, 0.5, 0.2).acceleration == (1.0,) * 6


def test_a_urdf_robot_keeps_its_own_speeds():
    robot = get_robot(str(ARM6))
    assert robot.max_velocity == (3.0,) * 6 and robot.max_acceleration == (URDF_ACCELERATION,) * 6
    limits = Limits.of(robot, velocity_scale=0.5)
    assert limits.velocity == (1.5,) * 6
    q = np.array([np.zeros(6), np.full(6, 1.0)])
    trajectory = time_parameterise(q, limits, 500.0)
    assert np.abs(trajectory.velocities).max() <= 1.5 + 1e-9
    assert np.abs(trajectory.velocities).max() > 1.5 * 0.99  # the robot's limit binds, not the UR5e's pi rad/s


def test_a_urdf_without_speed_limits_is_refused_in_one_line(tmp_path):
    text = ARM6.read_text().replace(' velocity="3"', "")
    (tmp_path / "slowless.urdf").write_text(text)
    robot = get_robot(str(tmp_path / "slowless.urdf"))
    assert all(math.isnan(v) for v in robot.max_velocity)
    with pytest.raises(TrajectoryError, match="no speed limit") as error:
        Limits.of(robot)
    assert len(str(error.value).splitlines()) == 1


def test_kgp_trajectory_times_a_path_within_the_robot_it_was_planned_for(tmp_path, capsys):
    scene = Workspace("arm6-cell", robot=str(ARM6), obstacles=(Box("table", (0.0, 0.0, -0.05), (1.6, 1.6, 0.1)),))
    save_workspace(scene, tmp_path / "w.yaml")
    rng = np.random.default_rng(4)
    with CollisionChecker(scene) as checker:
        while True:
            start, goal = random_query(checker, rng)
            result = make_planner("rrtconnect").plan(checker, start, goal, time_limit=2.0, seed=1)
            if result.success:
                break
    write_path(tmp_path / "p.json", result, scene.name, start, goal, robot=scene.robot, workspace_file=tmp_path / "w.yaml")
    assert _run(["trajectory", str(tmp_path / "p.json"), "--out", str(tmp_path / "t.csv")]) == 0, capsys.readouterr().err
    speeds = np.abs(read_trajectory_csv(tmp_path / "t.csv")[:, 7:13])
    assert speeds.max() <= 3.0 + 1e-6 and speeds.max() > 3.0 * 0.9  # arm6's 3 rad/s, not the UR5e's pi
