"""What a MoveIt scene says about the robot (kgp.moveit.attached, kgp.moveit.srdf): an object attached to tool0 or
wrist_3_link becomes the workspace's tool where the message puts it, the allowed collision matrix and an SRDF's
disable_collisions become allowed pairs, and both backends then honour them."""

from __future__ import annotations

import numpy as np
import yaml

from conftest import REPO
from kgp.moveit import import_scene
from kgp.robot import get_robot

SCENE = REPO / "tests" / "assets" / "moveit" / "cell_scene.yaml"
BASE = "1.0,0.5,0.75,0.007882237934,0.023722144247,0.948688077107,0.315223829289"


def with_robot_parts(tmp_path, attached: list, matrix: dict | None = None):
    scene = yaml.safe_load(SCENE.read_text())
    scene["robot_state"]["attached_collision_objects"] = attached
    if matrix is not None:
        scene["allowed_collision_matrix"] = matrix
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


def cup(link: str, z: float) -> dict:
    """A cylinder 0.1 m long, 0.03 m in radius, ``z`` [m] along the link's z axis (MoveIt's message form)."""
    return {"link_name": link, "touch_links": ["wrist_3_link", "robotiq_pad"],
            "object": {"id": "cup", "header": {"frame_id": link},
                       "primitives": [{"type": 3, "dimensions": [0.1, 0.03]}],
                       "primitive_poses": [{"position": {"x": 0.0, "y": 0.0, "z": z},
                                            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}]}}


def test_an_object_attached_to_tool0_or_wrist_3_becomes_the_tool_where_the_scene_puts_it(tmp_path):
    robot = get_robot("ur5")
    frames = robot.link_frames(np.zeros(6))
    flange_in_wrist_3 = float((np.linalg.inv(frames[6]) @ frames[7])[2, 3])  # tool0 lies along wrist_3's z
    for link, z in (("tool0", 0.06), ("wrist_3_link", flange_in_wrist_3 + 0.06)):
        tool = import_scene(with_robot_parts(tmp_path, [cup(link, z)]), "ur5", BASE, "cell").workspace.tool
        assert tool.name == "cup" and len(tool.shapes) == 1
        shape = tool.shapes[0]
        assert shape.shape == "cylinder" and np.allclose(shape.center, (0.0, 0.0, 0.06), atol=1e-9)
        assert np.isclose(shape.radius, 0.03) and np.isclose(shape.length, 0.1)
        assert np.allclose(np.abs(np.cos(shape.rpy[:2])), 1.0, atol=1e-9)  # its axis along tool0's z


def test_the_matrix_and_the_touch_links_are_allowed_pairs_and_honoured(tmp_path, make_checker):
    names = ["forearm_link", "wrist_3_link", "table", "cup"]
    enabled = [[False, True, False, False], [True, False, False, False], [False, False, False, True], [False, False, True, False]]
    matrix = {"entry_names": names, "entry_values": [{"enabled": row} for row in enabled]}
    imported = import_scene(with_robot_parts(tmp_path, [cup("tool0", 0.06)], matrix), "ur5", BASE, "cell")
    workspace = imported.workspace
    assert set(workspace.allowed_collisions) == {("forearm_link", "wrist_3_link"), ("tool0", "wrist_3_link")}
    assert any("table-cup" in note for note in imported.notes)  # an object pair is checked anyway, and said so
    bare = make_checker(workspace.__class__("arm", robot="ur5"))
    qs = bare.robot.sample(np.random.default_rng(8), 3000)
    forearm_wrist = [q for q in qs if {tuple(sorted(c[:2])) for c in bare.contacts(q)} == {("forearm_link", "wrist_3_link")}]
    assert forearm_wrist
    allowed = workspace.__class__("arm", robot="ur5", allowed_collisions=workspace.allowed_collisions)
    assert make_checker(allowed).is_valid_batch(np.array(forearm_wrist)).all()
    for q in forearm_wrist[:10]:  # each on a fresh client: pybullet's contacts carry over from the state before
        assert make_checker(allowed, backend="pybullet").is_valid(q)


def test_an_srdf_on_import_and_on_new(tmp_path, capsys):
    from kgp.cli import _run
    from kgp.world.workspace import load_workspace

    srdf = tmp_path / "ur5.srdf"
    srdf.write_text('<robot name="ur5"><group name="arm"/>'
                    '<disable_collisions link1="forearm_link" link2="wrist_3_link" reason="Never"/>'
                    '<disable_collisions link1="robotiq_pad" link2="wrist_3_link" reason="Adjacent"/></robot>')
    scene, out = with_robot_parts(tmp_path, []), tmp_path / "w.yaml"
    assert _run(["workspace", "import", str(scene), "--robot", "ur5", "--base", BASE, "--out", str(out),
                 "--srdf", str(srdf), "--tool", "robotiq-2f85-open"]) == 0
    assert "1 disable_collisions pair(s) name links ur5 does not have" in " ".join(capsys.readouterr().out.split())
    workspace = load_workspace(out)
    assert workspace.allowed_collisions == (("forearm_link", "wrist_3_link"),) and workspace.tool.name == "robotiq-2f85-open"
    assert _run(["workspace", "new", str(tmp_path / "n.yaml"), "--srdf", str(srdf)]) == 0
    assert load_workspace(tmp_path / "n.yaml").allowed_collisions == (("forearm_link", "wrist_3_link"),)
    srdf.write_text("<robot><disable_collisions link1='forearm_link'/></robot>")
    assert _run(["workspace", "new", str(tmp_path / "m.yaml"), "--srdf", str(srdf)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs link1 and link2" in err


def test_a_ur5_with_the_gripper_plans_on_a_compact_benchmark_scene_and_the_path_holds_with_the_tool(tmp_path, capsys):
    import json

    from kgp.cli import _run
    from kgp.collision import CollisionChecker
    from kgp.world.workspace import load_workspace

    assets = REPO / "tests" / "assets" / "moveit"
    out, problem, path = tmp_path / "cell.yaml", tmp_path / "pick.yaml", tmp_path / "path.json"
    assert _run(["workspace", "import", str(assets / "cell_scene_compact.yaml"), "--robot", "ur5", "--base", BASE,
                 "--out", str(out), "--request", str(assets / "cell_request_compact.yaml"), "--problem", str(problem),
                 "--tool", "ft300-2f85-open"]) == 0
    assert _run(["plan", "--problem", str(problem), "--planner", "rrtconnect", "--time", "5", "--out", str(path)]) == 0
    capsys.readouterr()
    waypoints = np.array(json.loads(path.read_text())["waypoints"])
    workspace = load_workspace(out)
    assert workspace.tool.name == "ft300-2f85-open"
    for backend in ("fast", "pybullet"):
        with CollisionChecker(workspace, backend=backend) as checker:
            assert checker.is_path_valid(waypoints)
