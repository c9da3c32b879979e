"""Planning for the UR5 and for a robot given by URDF path (tests/assets/arm6.urdf): every OMPL
planner, and kg-a, kg-b and kg-hybrid with their repair (the robot's own collision spheres), return
paths that the checker re-validates; the neural planners refuse the shipped UR5e model in one line."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.errors import FormatError
from kgp.planner.models import resolve_model
from kgp.planner.pathfile import read_path
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.robot.metrics import densify, ee_path_length
from kgp.sampling.reachability import Roadmap, RoadmapConfig

try:
    from kgp.contract.ompl import PLANNERS
except ImportError:  # before the planning package (another change in flight)
    from kgp.contract.ompl import PLANNERS
from conftest import REPO
from kgp.world.workspace import Box, Workspace, save_workspace

ARM6 = str(REPO / "tests" / "assets" / "arm6.urdf")
ROBOTS = ["ur5", ARM6]


def cell(robot: str) -> Workspace:
    return Workspace("other-robot", robot=robot, obstacles=(
        Box("table", (0.0, 0.0, -0.05), (1.6, 1.6, 0.1)),
        Box("pillar", (0.45, 0.0, 0.35), (0.12, 0.12, 0.7)),
        Box("shelf", (-0.3, 0.45, 0.4), (0.4, 0.2, 0.05), (0.0, 0.0, 0.5)),
    ))


def query(checker: CollisionChecker, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A start and goal, both valid, whose straight motion is not."""
    for _ in range(10_000):
        start, goal = checker.robot.sample(rng, 2)
        if checker.is_valid(start) and checker.is_valid(goal) and not checker.is_motion_valid(start, goal):
            return start, goal
    raise AssertionError("no query found in 10,000 draws")


@pytest.mark.parametrize("robot", ROBOTS)
def test_every_ompl_planner_plans_for_the_robot_and_its_path_is_valid(robot):
    rng = np.random.default_rng(7)
    with CollisionChecker(cell(robot)) as checker:
        # both ends in the largest free component, so that every planner can solve it
        start, goal = random_query(checker, rng, roadmap=Roadmap(checker, RoadmapConfig(nodes=600, seed=1)))
        for name in PLANNERS:
            result = make_planner(name).plan(checker, start, goal, time_limit=2.0, seed=3)
            if not result.success:  # wall-clock limits: one more try for a machine shared with other jobs
                result = make_planner(name).plan(checker, start, goal, time_limit=6.0, seed=4)
            assert result.success, name
            path = np.asarray(result.waypoints)
            assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
            assert checker.is_valid_batch(densify(path, checker.resolution)).all(), name
            # the path cost is the robot's own flange trace, not the UR5e's
            assert result.ee_path_length_m == pytest.approx(ee_path_length(path, checker.workspace.base, robot=checker.robot))


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_neural_planners_refuse_the_ur5e_model_in_one_line(robot):
    with pytest.raises(FormatError, match="checkpoint was trained for robot 'ur5e'; this needs") as info:
        resolve_model("kg-static", CollisionChecker(cell(robot)).robot.name)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_repairing_neural_planners_plan_for_the_robot_and_their_paths_are_valid(robot):
    """kg-a, kg-b and kg-hybrid with a stand-in predictor that walks straight into the obstacles: the
    repair (the robot's spheres) turns many of its steps into progress; every path is re-validated."""
    from standin import StepToward

    rng = np.random.default_rng(17)
    with CollisionChecker(cell(robot)) as checker:
        roadmap = Roadmap(checker, RoadmapConfig(nodes=600, seed=1))
        queries = [random_query(checker, rng, roadmap=roadmap) for _ in range(6)]
        for name in ("kg-a", "kg-b", "kg-hybrid"):
            planner = make_planner(name, model=StepToward())
            results = [planner.plan(checker, start, goal, time_limit=5.0, seed=3) for start, goal in queries]
            for (start, goal), result in zip(queries, results):
                if result.success:
                    path = np.asarray(result.waypoints)
                    assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
                    assert checker.first_invalid_segment(path) is None, name
                    assert checker.is_valid_batch(densify(path, checker.resolution)).all(), name
            assert sum(r.repair_rounds for r in results) > 0, name  # the repair ran, for this robot
            assert sum(r.success for r in results) >= (6 if name == "kg-hybrid" else 1), name


def test_kgp_plan_follows_the_workspace_robot_and_refuses_the_ur5e_model(tmp_path):
    save_workspace(cell(ARM6), tmp_path / "w.yaml")
    out = tmp_path / "path.json"
    run = subprocess.run([sys.executable, "-m", "kgp", "plan", "-w", str(tmp_path / "w.yaml"), "--planner", "rrtconnect",
                          "--seed", "5", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    document = read_path(out)
    with CollisionChecker(cell(ARM6)) as checker:
        path = np.asarray(document["waypoints"])
        assert document["success"] and checker.is_valid_batch(densify(path, checker.resolution)).all()
    run = subprocess.run([sys.executable, "-m", "kgp", "plan", "-w", str(tmp_path / "w.yaml"), "--planner", "kg-hybrid",
                          "--seed", "5"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 2 and "trained for robot 'ur5e'" in run.stderr and len(run.stderr.strip().splitlines()) == 1


def test_oracle_train_plan_for_ur5_record_the_robot_end_to_end(tmp_path):
    """A tiny ur5 model trained with the clearance penalty (the UR5's spheres): the dataset and the checkpoint
    record ur5, kg-b-paper and kg-hybrid (with repair) plan with it and their paths are re-validated, the
    UR5e refuses the model."""
    import h5py
    import torch

    save_workspace(cell("ur5"), tmp_path / "w.yaml")

    def kgp(*args):
        return subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, timeout=300, cwd=tmp_path)

    run = kgp("oracle", "--workspaces", "w.yaml", "--per", "12", "--planner", "rrtconnect", "--time", "0.5", "-j", "1",
              "--seed", "1", "--out", "d.h5")
    assert run.returncode == 0, run.stderr
    with h5py.File(tmp_path / "d.h5") as data:
        assert data.attrs["robot"] == "ur5"
    run = kgp("train", "--data", "d.h5", "--out", "run", "--epochs", "1", "--hidden", "8", "--layers", "1", "--threads", "1",
              "--clearance", "1", "--self-clearance", "1")
    assert run.returncode == 0, run.stderr
    assert torch.load(tmp_path / "run" / "last.pt", weights_only=True)["robot"] == "ur5"
    run = kgp("plan", "-w", "w.yaml", "--planner", "kg-b-paper", "--model", "run/last.pt", "--seed", "3", "--time", "1",
              "--out", "p.json")
    assert run.returncode in (0, 1), run.stderr  # 1: no path (a one-epoch network mostly fails), the file says so
    document = read_path(tmp_path / "p.json")
    assert document["planner"] == "kg-b-paper" and document["success"] == (run.returncode == 0)
    if document["success"]:
        with CollisionChecker(cell("ur5")) as checker:
            assert checker.is_valid_batch(densify(np.asarray(document["waypoints"]), checker.resolution)).all()
    run = kgp("plan", "-w", "w.yaml", "--planner", "kg-hybrid", "--model", "run/last.pt", "--seed", "3", "--time", "5",
              "--out", "h.json")
    assert run.returncode == 0, run.stderr  # kg-hybrid fills what the network misses with RRTConnect
    with CollisionChecker(cell("ur5")) as checker:
        assert checker.is_valid_batch(densify(np.asarray(read_path(tmp_path / "h.json")["waypoints"]), checker.resolution)).all()
    run = kgp("plan", "-w", str(REPO / "src" / "kgp" / "assets" / "workspaces" / "unseen" / "a.yaml"), "--planner", "kg-b-paper",
              "--model", "run/last.pt")
    assert run.returncode == 2 and "checkpoint was trained for robot 'ur5'; this needs 'ur5e'" in run.stderr
