"""Pictures that frame what matters: a roof over the robot drawn translucent, the goal's ghost, the CLI's options."""

from __future__ import annotations

import colorsys
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from kgp.pictures.render import GOAL_RGBA, render_scene
from kgp.scenes import make_workspace
from kgp.world.workspace import Box, Workspace, save_workspace

#: The robot's links in kgp's URDF: light steel blue (its hue [deg]).
ROBOT_HUE = colorsys.rgb_to_hsv(0.55, 0.7, 0.85)[0] * 360


def share(image: np.ndarray, hue: float, saturation: float = 0.2) -> float:
    """The fraction of pixels within 10 deg of ``hue`` and at least ``saturation``."""
    hsv = np.array([colorsys.rgb_to_hsv(*p) for p in image.reshape(-1, 3) / 255.0])
    near = np.abs((hsv[:, 0] * 360 - hue + 180) % 360 - 180) < 10
    return float(np.mean(near & (hsv[:, 1] >= saturation)))


def test_a_roof_seen_from_above_does_not_hide_the_robot(tmp_path):
    roof = Box("roof", center=(0.0, 0.0, 1.3), size=(2.0, 2.0, 0.02))
    workspace = Workspace("roofed", obstacles=(roof,), robot="ur5e")
    q = np.array([0.0, -1.2, 0.8, -1.2, -1.57, 0.0])
    render_scene(workspace, tmp_path / "top.png", q=q, width=96, height=72, view="top")
    image = np.asarray(Image.open(tmp_path / "top.png").convert("RGB"))
    assert share(image, ROBOT_HUE) > 0.01, "the robot is not seen through the roof"


def test_the_goal_is_drawn_as_a_ghost(tmp_path):
    workspace = make_workspace("disassembly", 0)
    goal = np.array([1.2, -1.2, 1.0, -1.4, -1.57, 0.0])
    render_scene(workspace, tmp_path / "ghost.png", q=np.zeros(6), width=120, height=90, goal=goal)
    image = np.asarray(Image.open(tmp_path / "ghost.png").convert("RGB"))
    hue = colorsys.rgb_to_hsv(*GOAL_RGBA[:3])[0] * 360
    assert share(image, hue, 0.3) > 0.003


def kgp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("args, message", [
    (["--view", "below"], "--view must be one of auto, front, side, top, iso, got 'below'"),
    (["--size", "10x10"], "--size: width and height must be 16-4096 px, got '10x10'"),
    (["--goal", "0,0,0,0,0,0", "--problem", "p.yaml"], "give one of --goal, --problem and --path, not --goal and --problem"),
])
def test_show_refuses_in_one_line(tmp_path, args, message):
    save_workspace(make_workspace("disassembly", 0, name="cell"), tmp_path / "cell.yaml")
    result = kgp("workspace", "show", str(tmp_path / "cell.yaml"), "--out", str(tmp_path / "x.png"), *args)
    assert result.returncode == 2
    assert result.stderr.strip() == f"kgp: error: {message}"


def test_show_draws_a_path_in_a_named_view(tmp_path):
    import json

    from kgp.files.formats import PATH_FORMAT

    save_workspace(make_workspace("shelf", 1, name="shelf"), tmp_path / "shelf.yaml")
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"format": PATH_FORMAT, "waypoints": [[0, -1.57, 1.57, -1.57, -1.57, 0], [0.6, -1.2, 1.2, -1.5, -1.57, 0]]}))
    result = kgp("workspace", "show", str(tmp_path / "shelf.yaml"), "--path", str(path), "--view", "side", "--size", "64x48",
                 "--out", str(tmp_path / "side.png"))
    assert result.returncode == 0, result.stderr
    assert Image.open(tmp_path / "side.png").size == (64, 48)
