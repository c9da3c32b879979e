"""Cylinder and sphere obstacles in workspace values and files (format kgp-workspace/3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import SHIPPED
from kgp.errors import WorkspaceError
from kgp.files.formats import WORKSPACE_FORMAT, WORKSPACE_FORMAT_V2, WORKSPACE_FORMAT_V3
from kgp.human import HumanArm
from kgp.world.workspace import Box, Cylinder, Sphere, Workspace, load_workspace, save_workspace

TABLE = {"name": "table", "center": [0.2, 0.0, -0.03], "size": [1.8, 1.6, 0.06]}
GOOD = {
    "format": "kgp-workspace/3",
    "name": "round",
    "robot": "ur5e",
    "base": [0.0, 0.0, 0.0],
    "obstacles": [
        TABLE,
        {"name": "pipe", "shape": "cylinder", "center": [0.5, 0.3, 0.2], "radius": 0.05, "length": 0.4, "rpy": [1.2, 0.0, 0.3]},
        {"name": "ball", "shape": "sphere", "center": [0.4, -0.3, 0.3], "radius": 0.08},
        {"name": "crate", "shape": "box", "center": [-0.4, 0.3, 0.1], "size": [0.2, 0.2, 0.2]},
    ],
}


def write(tmp_path, data) -> str:
    path = tmp_path / "ws.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_round_trip_and_the_written_format(tmp_path):
    workspace = Workspace.from_dict(GOOD)
    assert [type(o) for o in workspace.obstacles] == [Box, Cylinder, Sphere, Box]
    save_workspace(workspace, tmp_path / "out.yaml")
    assert load_workspace(tmp_path / "out.yaml") == workspace
    data = yaml.safe_load((tmp_path / "out.yaml").read_text())
    assert data["format"] == WORKSPACE_FORMAT_V3
    assert "shape" not in data["obstacles"][0] and "shape" not in data["obstacles"][3]  # absent means box
    assert data["obstacles"][2] == {"name": "ball", "shape": "sphere", "center": [0.4, -0.3, 0.3], "radius": 0.08}
    # the same boxes alone go back to /1, with a worker's arm to /2; with a worker and a sphere /3
    boxes = Workspace("b", obstacles=(workspace.obstacles[0], workspace.obstacles[3]), robot="ur5e")
    assert boxes.to_dict()["format"] == WORKSPACE_FORMAT
    arm = HumanArm(shoulder=(0.5, -0.9, 0.45))
    assert Workspace("b", obstacles=boxes.obstacles, human=arm, robot="ur5e").to_dict()["format"] == WORKSPACE_FORMAT_V2
    mixed = Workspace("m", obstacles=workspace.obstacles, human=arm, robot="ur5e")
    assert mixed.to_dict()["format"] == WORKSPACE_FORMAT_V3
    save_workspace(mixed, tmp_path / "mixed.yaml")
    assert load_workspace(tmp_path / "mixed.yaml") == mixed


@pytest.mark.parametrize("path", sorted(SHIPPED.rglob("*.yaml")), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_shipped_files_are_written_back_byte_for_byte(path):
    assert load_workspace(path).to_yaml(relative_to=path.parent) == path.read_text()


def edit(change):
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    change(data)
    return data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["obstacles"][1].update(radius=0.0), "obstacles[1]: obstacle 'pipe': radius must be a number in [0.001, 100] m, got 0"),
        (lambda d: d["obstacles"][1].update(length=101), "obstacle 'pipe': length must be a number in [0.001, 100] m"),
        (lambda d: d["obstacles"][1].update(length="long"), "obstacle 'pipe': length must be a number"),
        (lambda d: d["obstacles"][1].update(radius=True), "obstacle 'pipe': radius must be a number"),
        (lambda d: d["obstacles"][2].update(radius=float("nan")), "obstacle 'ball': radius must be a number"),
        (lambda d: d["obstacles"][1].update(rpy=[0, 0, 11]), "obstacle 'pipe': rpy must be 3 angles in [-10, 10] rad"),
        (lambda d: d["obstacles"][2].update(center=[0, 0, 101]), "obstacle 'ball': center must be 3 numbers in [-100, 100] m"),
        (lambda d: d["obstacles"][1].pop("length"), "obstacles[1]: missing key(s) length"),
        (lambda d: d["obstacles"][1].update(size=[1, 1, 1]), "obstacles[1]: unknown key(s) size for a cylinder; allowed: name, shape, center, radius, length, rpy"),
        (lambda d: d["obstacles"][2].update(rpy=[0, 0, 1]), "obstacles[2]: unknown key(s) rpy for a sphere"),
        (lambda d: d["obstacles"][2].update(shape="cone"), "obstacles[2]: shape must be one of box, cylinder, sphere, got 'cone'"),
        (lambda d: d["obstacles"][2].update(name="pipe"), "obstacle name 'pipe' is used twice"),
        (lambda d: d["obstacles"].append({"name": "post", "shape": "cylinder", "center": [0, 0, 0.1], "radius": 0.2, "length": 0.5}),
         "obstacle 'post' swallows the robot base"),
        (lambda d: d.update(format="kgp-workspace/2"), "obstacles[1]: unknown key(s) length, radius, shape; allowed: name, center, size, rpy "
                                                        "(cylinders and spheres need format 'kgp-workspace/3')"),
    ],
)
def test_invalid_entries_name_the_obstacle_and_the_field(tmp_path, change, message):
    path = write(tmp_path, edit(change))
    with pytest.raises(WorkspaceError) as info:
        load_workspace(path)
    assert str(info.value).startswith(path)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def _random_cylinder(rng) -> Cylinder:
    return Cylinder("c", tuple(rng.uniform(-1, 1, 3)), float(rng.uniform(0.01, 0.5)), float(rng.uniform(0.01, 1.0)),
                    tuple(rng.uniform(-math.pi, math.pi, 3)))


def test_contains_matches_the_definition(rng):
    for _ in range(30):
        cylinder = _random_cylinder(rng)
        points = np.asarray(cylinder.center) + rng.uniform(-0.8, 0.8, (500, 3))
        along = (points - cylinder.center) @ cylinder.axis
        radial = np.linalg.norm(points - cylinder.center - np.outer(along, cylinder.axis), axis=1)
        np.testing.assert_array_equal(cylinder.contains(points), (np.abs(along) < cylinder.length / 2) & (radial < cylinder.radius))
        sphere = Sphere("s", cylinder.center, cylinder.radius)
        np.testing.assert_array_equal(sphere.contains(points), np.linalg.norm(points - sphere.center, axis=1) < sphere.radius)


@pytest.mark.parametrize("kind", ["bounding", "inscribed"])
def test_corners_are_the_box_layout_of_the_chosen_points(rng, monkeypatch, kind):
    import kgp.world.obstacles

    monkeypatch.setattr(kgp.world.obstacles, "ROUND_CORNERS", kind)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for _ in range(30):
        cylinder = _random_cylinder(rng)
        local = (cylinder.corners() - cylinder.center) @ cylinder.rotation
        # the order of Box.corners: a network trained on boxes sees a box's layout
        np.testing.assert_array_equal(np.sign(local), signs)
        np.testing.assert_allclose(np.abs(local[:, 2]), cylinder.length / 2, atol=1e-12)
        radial = np.hypot(local[:, 0], local[:, 1])
        # bounding: the corners of the bounding box; inscribed: 4 points on each rim
        np.testing.assert_allclose(radial, cylinder.radius * (math.sqrt(2) if kind == "bounding" else 1.0), atol=1e-12)
        sphere = Sphere("s", cylinder.center, cylinder.radius)
        offsets = sphere.corners() - sphere.center
        np.testing.assert_array_equal(np.sign(offsets), signs)
        distance = np.linalg.norm(offsets, axis=1)
        np.testing.assert_allclose(distance, sphere.radius * (math.sqrt(3) if kind == "bounding" else 1.0), atol=1e-12)


VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True), st.text(max_size=8),
                   st.lists(st.floats(-200, 200), max_size=4), st.sampled_from(["box", "cylinder", "sphere", "cone"]))
KEYS = st.one_of(st.sampled_from(["name", "shape", "center", "size", "radius", "length", "rpy"]), st.integers(0, 3), st.text(max_size=5))


@settings(max_examples=300, deadline=None)
@given(entries=st.lists(st.dictionaries(KEYS, VALUES, max_size=7), max_size=3),
       version=st.sampled_from(["kgp-workspace/1", "kgp-workspace/2", "kgp-workspace/3"]))
def test_any_obstacle_entry_loads_or_is_one_line(entries, version):
    """Whatever an obstacle entry holds, a file is a workspace or one WorkspaceError line, never a traceback."""
    try:
        workspace = Workspace.from_dict({"format": version, "name": "fuzz", "obstacles": entries})
    except WorkspaceError as exc:
        assert "\n" not in str(exc)
    else:
        assert Workspace.from_yaml(workspace.to_yaml()) == workspace
