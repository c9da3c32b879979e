"""``kgp plan`` and ``kgp demo`` end to end with the shipped model."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.planner.models import shipped_model_path
from kgp.planner.pathfile import read_path
from kgp.world.workspace import load_workspace

WS01 = str(SHIPPED / "train" / "ws01.yaml")


def kgp(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def test_the_model_ships():
    assert shipped_model_path().is_file()


def test_both_shipped_models_load_by_name_and_their_commands_are_documented():
    import torch

    from conftest import REPO
    from kgp.planner.models import model_file, resolve_model

    assert resolve_model("kg-static", "ur5e").human_nodes == 0 and resolve_model(None, "ur5e").human_nodes == 0
    assert model_file(None) == shipped_model_path("kg-general")  # the default (issue 21)
    assert resolve_model("kg-dynamic", "ur5e").human_nodes == 4
    results = (REPO / "docs" / "results.md").read_text()
    for name in ("kg-general", "kg-static", "kg-dynamic"):
        saved = torch.load(shipped_model_path(name), weights_only=True)
        assert saved["command"] in results, name
        assert saved["dataset"]["sha256"] in results, name


def test_plan_with_the_shipped_model_writes_a_valid_path(tmp_path):
    out = tmp_path / "path.json"
    result = kgp("plan", "-w", WS01, "--planner", "kg-hybrid", "--seed", "4", "--out", str(out), "--render", str(tmp_path / "m.gif"))
    assert result.returncode == 0, result.stderr
    document = read_path(out)
    assert document["success"] and document["planner"] == "kg-hybrid" and document["workspace"] == "ws01"
    path = document["waypoints"]
    assert np.array_equal(path[0], document["start"]) and np.array_equal(path[-1], document["goal"])
    with CollisionChecker(load_workspace(WS01)) as checker:
        assert checker.is_path_valid(path)
    assert (tmp_path / "m.gif").read_bytes()[:6] == b"GIF89a"
    assert json.loads(out.read_text())["format"] == "kgp-path/1"


def test_plan_rejects_bad_queries_with_one_line(tmp_path):
    for args, needle in (
        (["--start", "0,0,0"], "6 joint values"),
        (["--start", "3.1416,0.1,0,0,0,0"], "outside the joint limits"),
        (["--start", "3.14,0.3,0,0,0,0"], "in collision"),
        (["--planner", "astar"], "unknown planner"),
        (["--option", "foo=1"], "does not take foo"),
        (["--option", "max_steps=many"], "takes an integer"),
        (["--option", "retreat"], "KEY=VALUE"),
        (["--option", "retreat=5"], "retreat must be a distance"),
    ):
        result = kgp("plan", "-w", WS01, *args)
        assert result.returncode == 2, (args, result.stderr)
        assert needle in result.stderr and "Traceback" not in result.stderr


def test_planner_options_reach_the_planner_and_the_summary(tmp_path):
    out = tmp_path / "path.json"
    result = kgp("plan", "-w", WS01, "--planner", "kg-b", "--option", "retreat=0", "--option", "shorten=contract",
                 "--seed", "4", "--out", str(out))
    assert result.returncode in (0, 1), result.stderr  # solved or not: the options were taken
    assert "retreat=0.0, shorten=contract" in result.stdout
    assert read_path(out)["planner"] == "kg-b"


def test_a_checkpoint_for_another_robot_is_refused(tmp_path):
    import torch

    data = torch.load(shipped_model_path(), weights_only=True)
    data["robot"] = "panda"
    torch.save(data, tmp_path / "panda.pt")
    result = kgp("plan", "-w", WS01, "--model", str(tmp_path / "panda.pt"))
    assert result.returncode == 2 and "trained for robot 'panda'" in result.stderr


def test_demo_compares_and_renders(tmp_path):
    result = kgp("demo", "--queries", "2", "--workspaces", "1", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    for name in ("kg-b", "kg-hybrid", "rrt"):
        assert name in result.stdout
    # kg-hybrid solves nearly everything, so there is a motion to render
    assert (tmp_path / "kgp-demo.gif").read_bytes()[:6] == b"GIF89a"
    assert json.loads((tmp_path / "kgp-demo.json").read_text())["success"]
    # the demo path's timed trajectory: from its start to its end, at rest at both
    from kgp.trajectory.export import read_trajectory_csv

    table = read_trajectory_csv(tmp_path / "kgp-demo-trajectory.csv")
    path = read_path(tmp_path / "kgp-demo.json")["waypoints"]
    assert np.array_equal(table[0, 1:7], path[0]) and np.array_equal(table[-1, 1:7], path[-1])
    assert not table[[0, -1], 7:13].any() and np.all(np.diff(table[:, 0]) > 0)
