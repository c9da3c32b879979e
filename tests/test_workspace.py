"""Workspace values and YAML files: round trips and validation messages."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from kgp.errors import WorkspaceError
from kgp.scenes import TEMPLATES, make_workspace
from kgp.world.rotations import rpy_matrix
from kgp.world.workspace import Box, Workspace, load_workspace, save_workspace

GOOD = {
    "format": "kgp-workspace/1",
    "name": "ws",
    "robot": "ur5e",
    "base": [0.0, 0.0, 0.0],
    "obstacles": [
        {"name": "table", "center": [0.2, 0.0, -0.03], "size": [1.8, 1.6, 0.06]},
        {"name": "desktop", "center": [0.55, 0.25, 0.22], "size": [0.2, 0.45, 0.44], "rpy": [0.0, 0.0, 0.4]},
    ],
}


def write(tmp_path, data) -> str:
    path = tmp_path / "ws.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_round_trip(tmp_path):
    workspace = Workspace.from_dict(GOOD)
    save_workspace(workspace, tmp_path / "out.yaml")
    assert load_workspace(tmp_path / "out.yaml") == workspace


@pytest.mark.parametrize("template", sorted(TEMPLATES))
def test_templates_are_pure_functions_of_the_seed(template, tmp_path):
    a, b = make_workspace(template, 7), make_workspace(template, 7)
    assert a == b and a != make_workspace(template, 8)
    save_workspace(a, tmp_path / "t.yaml")
    assert load_workspace(tmp_path / "t.yaml") == a


def edit(change):
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    change(data)
    return data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.update(colour="red"), "unknown key(s) colour"),
        (lambda d: d.update(format="kgp-workspace/9"), "format must be"),
        (lambda d: d["obstacles"][1].update(size=[0.2, 0.45]), "obstacles[1]: obstacle 'desktop': size must be a list of 3 numbers"),
        (lambda d: d["obstacles"][1].update(size=[0.2, 0.0, 0.4]), "size must be 3 positive numbers"),
        (lambda d: d["obstacles"][1].update(center=[0.2, float("nan"), 0.4]), "must be finite"),
        (lambda d: d["obstacles"][1].update(name="table"), "used twice"),
        (lambda d: d["obstacles"][1].update(weight=3), "obstacles[1]: unknown key(s) weight"),
        (lambda d: d["obstacles"][1].pop("center"), "missing key(s) center"),
        (lambda d: d["obstacles"].append({"name": "crate", "center": [0, 0, 0.05], "size": [0.4, 0.4, 0.4]}), "swallows the robot base"),
        (lambda d: d.update(robot="panda"), "robot: unknown robot 'panda'; allowed: ur5e, ur5"),
        (lambda d: d.update(base=[0, 0]), "base must be a list of 3 numbers"),
    ],
)
def test_invalid_files_name_file_field_and_rule(tmp_path, change, message):
    path = write(tmp_path, edit(change))
    with pytest.raises(WorkspaceError) as info:
        load_workspace(path)
    assert str(info.value).startswith(path)
    assert message in str(info.value)


def test_not_yaml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("obstacles: [\n")
    with pytest.raises(WorkspaceError, match="not valid YAML"):
        load_workspace(bad)
    with pytest.raises(WorkspaceError, match="no such workspace file"):
        load_workspace(tmp_path / "nope.yaml")


def test_corners_are_the_box_vertices(rng):
    for _ in range(50):
        box = Box("b", tuple(rng.uniform(-1, 1, 3)), tuple(rng.uniform(0.05, 1, 3)), tuple(rng.uniform(-math.pi, math.pi, 3)))
        corners = box.corners()
        np.testing.assert_allclose(corners.mean(axis=0), box.center, atol=1e-12)
        local = (corners - box.center) @ box.rotation
        np.testing.assert_allclose(np.abs(local), np.broadcast_to(np.asarray(box.size) / 2, (8, 3)), atol=1e-12)
        assert not box.contains(corners * 1.0 + (corners - box.center) * 1e-6).any()
        assert box.contains(np.asarray(box.center)[None]).all()


def test_rpy_matrix_is_a_rotation(rng):
    for rpy in rng.uniform(-math.pi, math.pi, (50, 3)):
        r = rpy_matrix(rpy)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_a_workspace_value_names_its_robot_and_a_file_without_one_means_the_ur5e(tmp_path):
    with pytest.raises(TypeError, match="robot"):
        Workspace("cell")  # a value never assumes its robot
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump({"format": "kgp-workspace/1", "name": "cell", "obstacles": []}))
    assert load_workspace(path).robot == "ur5e"  # the reader's default: every file of before the choice
