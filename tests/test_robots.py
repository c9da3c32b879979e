"""Robots as files: the shipped UR5 beside the UR5e, and a 6R arm read from a URDF path
(tests/assets/arm6.urdf: a fixed pedestal joint, x/y/tilted axes, turned origins)."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import REPO
from conftest import urdf_generator as generator
from kgp.backends.quiet import import_pybullet, quiet
from kgp.collision import CollisionChecker
from kgp.errors import ConfigurationError, FormatError, KgpError, WorkspaceError
from kgp.robot import UR5, UR5E, get_robot, load_urdf_robot
from kgp.world.workspace import Box, Workspace, load_workspace, save_workspace

ARM6 = REPO / "tests" / "assets" / "arm6.urdf"
ASSETS = Path(str(resources.files("kgp") / "assets"))


def reference_frames(path: Path, names: tuple[str, ...], q: np.ndarray) -> dict[str, np.ndarray]:
    """Link frames (4, 4) of every link of a URDF at ``q`` (by joint name), written independently
    of kgp: scipy's rotations, one joint at a time from the root."""
    root = ET.parse(path).getroot()
    values = dict(zip(names, q))
    frames = {}
    joints = root.findall("joint")
    children = {j.find("child").get("link") for j in joints}
    frames.update({link.get("name"): np.eye(4) for link in root.findall("link") if link.get("name") not in children})
    while len(frames) < len(root.findall("link")):
        for joint in joints:
            parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
            if parent not in frames or child in frames:
                continue
            origin = joint.find("origin")
            local = np.eye(4)
            local[:3, :3] = Rotation.from_euler("xyz", [float(v) for v in origin.get("rpy").split()]).as_matrix()
            local[:3, 3] = [float(v) for v in origin.get("xyz").split()]
            motion = np.eye(4)
            if joint.get("type") != "fixed":
                axis = np.array([float(v) for v in joint.find("axis").get("xyz").split()])
                motion[:3, :3] = Rotation.from_rotvec(axis / np.linalg.norm(axis) * values[joint.get("name")]).as_matrix()
            frames[child] = frames[parent] @ local @ motion
    return frames




def test_shipped_ur5_files_are_the_generators_output():
    """Regenerate with: python tools/make_ur5e_urdf.py"""
    make = generator()
    assert (ASSETS / "ur5.urdf").read_text() == make.urdf_text(robot="ur5")
    assert (ASSETS / "ur5_standard.urdf").read_text() == make.urdf_text(standard=True, robot="ur5")
    assert (ASSETS / "ur5e.urdf").read_text() == make.urdf_text()


def test_shipped_names_and_paths():
    assert get_robot("ur5e") is UR5E and get_robot("ur5") is UR5
    arm = get_robot(str(ARM6))
    assert arm.name == str(ARM6) and arm.urdf_path == ARM6
    assert arm.joint_names == ("j1", "j2", "j3", "j4", "j5", "j6")
    assert arm.link_names == ("base_link", "link1", "link2", "link3", "link4", "link5", "link6", "tool0")
    assert arm.lower == (-3.0, -2.0, -2.5, -3.1, -2.0, -3.14) and arm.upper[1] == 2.0
    assert get_robot("arm6.urdf", relative_to=ARM6.parent) is arm
    with pytest.raises(ConfigurationError, match="unknown robot 'panda'; allowed: ur5e, ur5"):
        get_robot("panda")


@pytest.mark.parametrize("robot", [UR5E, UR5])
def test_dh_fast_path_equals_the_urdf_chain(robot, rng):
    """The DH product (the fast path) and the URDF's joints agree; the files round to 1e-9."""
    from_file = load_urdf_robot(str(robot.urdf_path))
    assert from_file.dh is None and robot.dh is not None
    qs = robot.sample(rng, 300)
    assert np.abs(from_file.link_frames(qs, [0.1, -0.2, 0.3]) - robot.link_frames(qs, [0.1, -0.2, 0.3])).max() <= 1e-9
    if robot is UR5E:
        np.testing.assert_array_equal(robot.link_frames(qs), UR5E.link_frames(qs))


@pytest.mark.parametrize("path", [ARM6, ASSETS / "ur5.urdf", ASSETS / "ur5e.urdf"])
def test_urdf_fk_equals_an_independent_product_to_1e_9(path, rng):
    robot = load_urdf_robot(str(path))
    for q in robot.sample(rng, 100):
        reference = reference_frames(path, robot.joint_names, q)
        frames = robot.link_frames(q)
        for i, link in enumerate(robot.link_names):
            assert np.abs(frames[i] - reference[link]).max() <= 1e-9, link


@pytest.mark.parametrize("name", [str(ARM6), "ur5"])
def test_urdf_fk_equals_pybullets_link_frames(name, rng):
    """pybullet keeps link frames in single precision (its quaternions' norms are 1 +- 2e-8):
    measured 5.8e-8 m at most, so the bound here is 2e-7 m; the 1e-9 m check is the
    independent product above."""
    robot = get_robot(name)
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        with quiet(1):
            body = p.loadURDF(str(robot.urdf_path), useFixedBase=True, physicsClientId=client)
        info = [p.getJointInfo(body, j, physicsClientId=client) for j in range(p.getNumJoints(body, physicsClientId=client))]
        joint_index = {row[1].decode(): row[0] for row in info}
        link_index = {row[12].decode(): row[0] for row in info}
        joints = [joint_index[n] for n in robot.joint_names]
        worst = 0.0
        for q in robot.sample(rng, 100):
            p.resetJointStatesMultiDof(body, joints, [[v] for v in q], physicsClientId=client)
            frames = robot.link_frames(q)
            for i, link in enumerate(robot.link_names[1:], start=1):
                state = p.getLinkState(body, link_index[link], computeForwardKinematics=True, physicsClientId=client)
                rotation = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
                worst = max(worst, np.abs(np.array(state[4]) - frames[i, :3, 3]).max())
                assert np.abs(rotation - frames[i, :3, :3]).max() <= 1e-6
        assert worst <= 2e-7
    finally:
        p.disconnect(physicsClientId=client)


def _edited(tmp_path, old: str, new: str) -> str:
    text = ARM6.read_text()
    assert old in text
    path = tmp_path / "edited.urdf"
    path.write_text(text.replace(old, new, 1))
    return str(path)


@pytest.mark.parametrize(
    "old, new, message",
    [
        ('<sphere radius="0.05"/>', '<mesh filename="wrist.stl"/>', "<mesh> is not supported"),
        ('type="revolute">\n    <parent link="link5"/>', 'type="fixed">\n    <parent link="link5"/>', "moving joints (revolute, revolute, revolute, revolute, revolute)"),
        ('type="revolute">\n    <parent link="link1"/>', 'type="prismatic">\n    <parent link="link1"/>', "revolute, prismatic"),
        ('type="fixed">\n    <parent link="base_link"/>', 'type="revolute">\n    <parent link="base_link"/>', "moving joints"),
        ('<limit lower="-2.5" upper="2.5"', '<limit', "joint 'j3' needs finite <limit lower upper>"),
        ('<child link="tool0"/>', '<child link="flange"/>', "no link 'tool0'"),
    ],
)
def test_unsupported_robots_are_refused_in_one_line(tmp_path, old, new, message):
    path = _edited(tmp_path, old, new)
    if "flange" in new:
        path = _edited(tmp_path, '<link name="tool0">', '<link name="flange">')
        Path(path).write_text(Path(path).read_text().replace('<child link="tool0"/>', '<child link="flange"/>'))
    with pytest.raises((ConfigurationError, FormatError)) as info:
        get_robot(path)
    assert message in str(info.value) and "\n" not in str(info.value)
    if "moving joints" in message or "no link" in message:
        assert "supported: 6 revolute joints" in str(info.value)


def test_an_extra_moving_joint_off_the_chain_is_refused(tmp_path):
    path = _edited(tmp_path, '<joint name="tool_joint" type="fixed">',
                   '<joint name="finger" type="revolute"><parent link="link6"/><child link="finger"/>'
                   '<axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>\n  <joint name="tool_joint" type="fixed">')
    Path(path).write_text(Path(path).read_text().replace('<link name="tool0">', '<link name="finger"/>\n  <link name="tool0">'))
    with pytest.raises(ConfigurationError, match="joint\\(s\\) finger move but are not on the chain"):
        get_robot(path)


def test_boxes_on_a_moving_link_load_for_pybullet_and_the_fast_checker_refuses(tmp_path):
    path = _edited(tmp_path, '<sphere radius="0.05"/>', '<box size="0.1 0.1 0.1"/>')
    workspace = Workspace("boxed", robot=path)
    with CollisionChecker(workspace, backend="pybullet") as checker:
        assert checker.is_valid(np.zeros(6))
    with pytest.raises(KgpError, match="<box> is not supported by the exact checker"):
        CollisionChecker(workspace, backend="fast")


def test_a_workspace_names_its_urdf_relative_to_its_file(tmp_path):
    folder = tmp_path / "cell"
    folder.mkdir()
    (folder / "arm.urdf").write_text(ARM6.read_text())
    (folder / "w.yaml").write_text("format: kgp-workspace/1\nname: cell\nrobot: arm.urdf\nbase: [0, 0, 0]\nobstacles: []\n")
    workspace = load_workspace(folder / "w.yaml")
    assert workspace.robot == str((folder / "arm.urdf").resolve())
    save_workspace(workspace, folder / "again.yaml")
    assert "robot: arm.urdf" in (folder / "again.yaml").read_text()
    assert load_workspace(folder / "again.yaml") == workspace
    (folder / "bad.yaml").write_text("format: kgp-workspace/1\nname: cell\nrobot: missing.urdf\nbase: [0, 0, 0]\nobstacles: []\n")
    with pytest.raises(WorkspaceError, match="missing.urdf' is not a file"):
        load_workspace(folder / "bad.yaml")


@pytest.mark.parametrize("name", ["ur5", str(ARM6)])
def test_both_backends_agree_and_name_the_robots_links(name, rng):
    workspace = Workspace("agree", robot=name, obstacles=(Box("b", (0.45, 0.25, 0.3), (0.3, 0.2, 0.4), (0.2, 0.1, 0.4)),))
    with CollisionChecker(workspace, backend="fast") as fast, CollisionChecker(workspace, backend="pybullet") as bullet:
        assert fast.is_valid(np.zeros(6)) and bullet.is_valid(np.zeros(6))
        qs = fast.robot.sample(rng, 2000)
        free_fast, free_bullet = fast.is_valid_batch(qs), bullet.is_valid_batch(qs)
        assert 0.3 < free_fast.mean() < 0.95
        assert np.mean(free_fast != free_bullet) <= 0.005  # pybullet's 1 mm margins: docs/collision.md
        robot = fast.robot
        hit = qs[np.flatnonzero(~free_fast & ~free_bullet)[0]]
        for contact in bullet._backend.contacts(hit):
            assert contact[0] in robot.link_names
        for contact in fast._backend.contacts(hit):
            assert contact[0] in robot.link_names


def test_validate_names_the_robots_joint():
    arm = get_robot(str(ARM6))
    with pytest.raises(ConfigurationError, match=r"at j2 \(allowed \[-2.0000, 2.0000\] rad\)"):
        arm.validate([0.0, 2.5, 0.0, 0.0, 0.0, 0.0])


def test_closed_form_ik_follows_the_robots_dh(rng):
    from kgp.errors import PoseError
    from kgp.robot.ik import fk, ik, ik_unlimited, pose_error

    for q in UR5.sample(rng, 100):
        target = fk(q, UR5)
        solutions = ik(target, robot=UR5)
        assert np.min(np.abs(solutions - q).max(axis=1)) <= 1e-7
        for solution in solutions:
            position, angle = pose_error(fk(solution, UR5), target)
            assert position <= 1e-7 and angle <= 1e-7
        # the UR5e's table gives other joints for the same pose: the table is really used
        assert not np.any(np.abs(ik_unlimited(target, UR5E) - q).max(axis=1) <= 1e-6) if len(ik_unlimited(target, UR5E)) else True
    with pytest.raises(PoseError, match="closed-form IK of a UR-family arm"):
        ik(np.eye(4), robot=get_robot(str(ARM6)))


def test_kgp_workspace_new_takes_the_robot(tmp_path):
    import subprocess

    def kgp(*args):
        return subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, timeout=120, cwd=tmp_path)

    (tmp_path / "arm.urdf").write_text(ARM6.read_text())
    assert kgp("workspace", "new", "a.yaml", "--robot", "ur5").returncode == 0
    assert load_workspace(tmp_path / "a.yaml").robot == "ur5"
    assert kgp("workspace", "new", "b.yaml", "--robot", "arm.urdf").returncode == 0
    assert "robot: arm.urdf" in (tmp_path / "b.yaml").read_text()
    run = kgp("workspace", "new", "c.yaml", "--robot", "panda")
    assert run.returncode == 2 and run.stderr.strip() == "kgp: error: robot: unknown robot 'panda'; allowed: ur5e, ur5 or the path of a .urdf file"
