"""kgp.pictures.camera: the picture's camera sees every point of interest, and ``auto`` looks past a wall, not through it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kgp.errors import InputError
from kgp.pictures.camera import VIEWS, crossings, facing, frame_camera, parse_size, robot_points
from kgp.scenes import make_workspace
from kgp.world.workspace import Box, Workspace


def project(camera, points: np.ndarray, aspect: float) -> np.ndarray:
    """Normalised image coordinates (N, 2) of ``points``: inside the picture when both are within [-1, 1]."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (camera.eye, camera.target, camera.up))
    back = (eye - target) / np.linalg.norm(eye - target)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    true_up = np.cross(back, right)
    rel = points - eye
    depth = -(rel @ back)
    tan_v = math.tan(math.radians(camera.fov) / 2)
    return np.stack([(rel @ right) / (depth * tan_v * aspect), (rel @ true_up) / (depth * tan_v)], axis=1)


@pytest.mark.parametrize("template", ["disassembly", "shelf", "cage", "table-under"])
@pytest.mark.parametrize("view", VIEWS)
def test_every_point_of_interest_is_in_the_picture(template, view):
    workspace = make_workspace(template, 3)
    qs = np.random.default_rng(0).uniform(-2, 2, (3, 6))
    points = robot_points(workspace, qs)
    camera = frame_camera(workspace, points, view, 4 / 3)
    xy = project(camera, points, 4 / 3)
    assert np.all(np.abs(xy) <= 1.0), f"{template} {view}: a point out of the picture ({np.abs(xy).max():.2f})"


def test_auto_looks_past_a_wall_between_a_side_and_the_robot():
    wall = Box("wall", center=(0.0, 0.7, 0.6), size=(2.0, 0.05, 1.2))
    workspace = Workspace("walled", obstacles=(wall,), robot="ur5e")
    points = robot_points(workspace, np.array([[0.0, -1.57, 0.0, -1.57, 0.0, 0.0]]))
    camera = frame_camera(workspace, points, "auto")
    assert not crossings(workspace, np.asarray(camera.eye), points).any()
    # from beyond the wall, the wall hides the robot
    assert crossings(workspace, np.array([0.0, 3.0, 0.6]), points).any()


def test_facing_points_at_the_work():
    workspace = Workspace("one", obstacles=(Box("target", center=(0.0, -0.6, 0.2), size=(0.2, 0.2, 0.2)),), robot="ur5e")
    assert facing(workspace) == pytest.approx(-math.pi / 2)


def test_size_is_width_by_height():
    assert parse_size("800x600") == (800, 600)
    for bad in ("800", "axb", "8x6", "10000x10"):
        with pytest.raises(InputError, match="--size"):
            parse_size(bad)
