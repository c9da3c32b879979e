"""Tools (kgp.world.tool): the capsules that stand for a box or a cylinder hold it, the shipped tools read, a workspace
names its tool by name, file or inline (format /4) and reads back the same, bad tool input is one line, and a
pose goal puts the TCP, not the flange, at the pose."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.errors import WorkspaceError
from kgp.world.rotations import rpy_matrix
from kgp.world.tool import Tool, ToolShape, get_tool, shipped_tools
from kgp.world.workspace import Workspace, load_workspace, save_workspace


def inside_capsules(points: np.ndarray, capsules) -> np.ndarray:
    """Whether each point (N, 3) lies in some capsule (p0, p1, radius)."""
    hit = np.zeros(len(points), dtype=bool)
    for p0, p1, radius in capsules:
        axis = p1 - p0
        t = np.clip((points - p0) @ axis / max(float(axis @ axis), 1e-300), 0.0, 1.0)
        hit |= np.linalg.norm(points - (p0 + t[:, None] * axis), axis=1) <= radius + 1e-12
    return hit


@pytest.mark.parametrize("seed", range(6))
def test_the_capsules_of_a_box_or_a_cylinder_hold_every_point_of_it(seed):
    rng = np.random.default_rng(seed)
    rpy = tuple(rng.uniform(-3, 3, 3))
    centre = tuple(rng.uniform(-0.1, 0.1, 3))
    size = tuple(rng.uniform(0.005, 0.2, 3))
    radius, length = rng.uniform(0.005, 0.1), rng.uniform(0.005, 0.2)
    rotation = rpy_matrix(rpy)
    u = rng.uniform(-1, 1, (4000, 3))
    box = ToolShape("box", centre, size=size, rpy=rpy)
    points = np.asarray(centre) + (u * np.asarray(size) / 2) @ rotation.T
    assert inside_capsules(points, box.capsules()).all()
    cylinder = ToolShape("cylinder", centre, radius=radius, length=length, rpy=rpy)
    disc = u[:, :2][np.linalg.norm(u[:, :2], axis=1) <= 1]
    local = np.column_stack([disc * radius, u[: len(disc), 2] * length / 2])
    assert inside_capsules(np.asarray(centre) + local @ rotation.T, cylinder.capsules()).all()
    # and not far past it: every capsule's axis inside the shape's bounding sphere
    for shape, bound in ((box, np.linalg.norm(size) / 2), (cylinder, np.hypot(radius, length / 2))):
        assert all(np.linalg.norm(p - centre) <= bound + 1e-9 for p0, p1, _ in shape.capsules() for p in (p0, p1))


def test_every_shipped_tool_reads_and_has_a_few_capsules_in_front_of_the_flange():
    assert {"robotiq-2f85-open", "robotiq-2f85-closed", "ft300-plate", "vacuum-cup"} <= set(shipped_tools())
    for name in shipped_tools():
        tool = get_tool(name)
        capsules = tool.capsules()
        assert tool.name == name and 1 <= len(capsules) <= 8
        assert min(min(p0[2], p1[2]) - r for p0, p1, r in capsules) > -0.03  # at most a rounded end behind the flange
        assert tool.tcp[2] > 0


def test_a_workspace_names_its_tool_by_name_file_or_inline_and_reads_back_the_same(tmp_path):
    inline = Tool("stick", (ToolShape("capsule", (0, 0, 0.1), radius=0.02, length=0.16),), tcp=(0, 0, 0.2))
    (tmp_path / "tools").mkdir()
    (tmp_path / "tools" / "stick.yaml").write_text(__import__("yaml").safe_dump(inline.to_dict()))
    from_file = get_tool(str(tmp_path / "tools" / "stick.yaml"))
    for tool, written in ((get_tool("vacuum-cup"), "vacuum-cup"), (from_file, "tools/stick.yaml"), (inline, None)):
        workspace = Workspace("w", tool=tool, allowed_collisions=(("wrist_1_link", "forearm_link"),), robot="ur5e")
        save_workspace(workspace, tmp_path / "w.yaml")
        text = (tmp_path / "w.yaml").read_text()
        assert "format: kgp-workspace/4" in text
        assert (f"tool: {written}" in text) if written else "shapes:" in text
        again = load_workspace(tmp_path / "w.yaml")
        assert again.tool == tool and again.allowed_collisions == (("forearm_link", "wrist_1_link"),)
    assert Workspace("w", robot="ur5e").format != "kgp-workspace/4"  # no tool: the old formats still


@pytest.mark.parametrize(("tool", "needle"), [
    ("gripper", "unknown tool 'gripper'; allowed: "),
    ({"name": "t", "shapes": []}, "a tool has 1 to 32 shapes"),
    ({"name": "t", "shapes": [{"shape": "cone", "center": [0, 0, 0]}]}, "whose shape is one of sphere"),
    ({"name": "t", "shapes": [{"shape": "sphere", "center": [0, 0, 0], "radius": -1}]}, "radius must be a number"),
    ({"name": "t", "shapes": [{"shape": "sphere", "center": [0, 0, 3], "radius": 0.1}]}, "reaches 3.100 m from the flange"),
    ({"name": "t", "grip": 1, "shapes": []}, "unknown key(s) grip"),
])
def test_a_bad_tool_is_refused_in_one_line(tmp_path, capsys, tool, needle):
    import yaml

    from kgp.cli import _run

    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump({"format": "kgp-workspace/4", "name": "w", "tool": tool}))
    with pytest.raises(WorkspaceError, match=None) as caught:
        load_workspace(path)
    assert needle in str(caught.value)
    assert _run(["workspace", "check", str(path), "--samples", "10", "--pairs", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_a_pose_goal_puts_the_tcp_at_the_pose(make_checker):
    from kgp.planner.poses import pose_configurations
    from kgp.robot import UR5E
    from kgp.robot.ik import Pose, fk

    tool = get_tool("robotiq-2f85-open")
    pose = Pose((0.45, -0.2, 0.3), (np.pi, 0.0, 0.0))
    for workspace, offset in ((Workspace("w", robot="ur5e"), np.eye(4)), (Workspace("w", tool=tool, robot="ur5e"), tool.tcp_matrix())):
        solutions = pose_configurations(make_checker(workspace), pose)
        for q in solutions:
            assert np.allclose(fk(q, UR5E) @ offset, pose.matrix(), atol=1e-7)
