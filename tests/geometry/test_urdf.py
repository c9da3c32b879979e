"""The robot model read from the URDF: shapes, pairs, and kinematics equal to pybullet's link frames."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.backends.bullet import load_robot
from kgp.backends.quiet import import_pybullet
from kgp.errors import FormatError
from kgp.geometry import Scene, parse_urdf, read_urdf
from kgp.robot import CAPSULES, LINK_NAMES, UR5E
from kgp.world.workspace import Box


@pytest.fixture(scope="module")
def model():
    return read_urdf(UR5E.urdf_path)


def test_capsules_are_those_of_kgp_robot(model):
    assert model.links == LINK_NAMES
    assert len(model.capsules) == len(CAPSULES)
    for shape, capsule in zip(model.capsules, CAPSULES):
        assert model.links[shape.link] == capsule.link and shape.radius == capsule.radius
        ends = sorted([tuple(np.round(shape.p0, 9)), tuple(np.round(shape.p1, 9))])
        assert np.allclose(ends, sorted([capsule.p0, capsule.p1]), atol=1e-9)
    (base,) = model.cylinders
    assert base.radius == 0.075 and base.half_length == 0.045 and np.allclose(base.center, [0, 0, 0.045])


def test_self_pairs_are_every_link_pair_but_parent_and_child(model):
    pairs = model.self_pairs()
    assert len(pairs) == 15  # 7 shaped links: 21 pairs less 6 parent/child
    assert all(b - a >= 2 for a, b in pairs)  # a chain: parent/child are neighbours
    assert (0, 2) in pairs and (0, 6) in pairs  # the base housing against the upper arm ... wrist 3


def test_kinematics_equal_pybullet_link_frames(model):
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        base = (0.1, -0.2, 0.3)
        body = load_robot(client, UR5E, base)
        scene = Scene(model, base)
        rng = np.random.default_rng(0)
        for q in UR5E.sample(rng, 50):
            p.resetJointStatesMultiDof(body, list(range(6)), [[v] for v in q], physicsClientId=client)
            rotations, origins = scene.link_poses(q)
            for link in range(1, 7):
                state = p.getLinkState(body, link - 1, computeForwardKinematics=True, physicsClientId=client)
                np.testing.assert_allclose(origins[link], state[4], atol=1e-7)  # pybullet rounds to ~1e-8
                np.testing.assert_allclose(rotations[link], np.reshape(p.getMatrixFromQuaternion(state[5]), (3, 3)), atol=1e-6)  # its quaternions are single precision
            np.testing.assert_allclose(origins, UR5E.link_frames(q, np.asarray(base))[:, :3, 3], atol=1e-9)  # and the DH model
    finally:
        p.disconnect(physicsClientId=client)


TWO_LINKS = """<robot name="pendulum">
  <link name="root"/>
  <link name="arm"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
    <geometry><capsule radius="0.05" length="0.5"/></geometry></collision></link>
  <joint name="hinge" type="revolute"><parent link="root"/><child link="arm"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"""


def test_a_second_robot_is_a_new_file_not_new_code():
    model = parse_urdf(TWO_LINKS)
    assert model.dof == 1 and len(model.capsules) == 1
    # the arm swings about z at height 1: a box at x = 0.4 blocks it at q = 0, not at q = pi / 2
    scene = Scene(model, (0.0, 0.0, 0.0), [Box("post", (0.4, 0.0, 1.0), (0.1, 0.1, 0.1))])
    assert scene.free(np.array([[0.0], [np.pi / 2]])).tolist() == [False, True]
    assert scene.clearance(np.array([np.pi])) == pytest.approx(0.35 - 0.05, abs=1e-9)  # pointing away: box face 0.35 m off


@pytest.mark.parametrize(
    ("geometry", "message"),
    [('<box size="1 1 1"/>', "not supported"), ('<mesh filename="arm.stl"/>', "not supported"),
     ('<capsule radius="-1" length="0.5"/>', "positive radius"), ("", "exactly one shape")],
)
def test_shapes_the_checker_cannot_test_are_refused_not_dropped(geometry, message):
    text = TWO_LINKS.replace('<capsule radius="0.05" length="0.5"/>', geometry)
    with pytest.raises(FormatError, match=message):
        parse_urdf(text)
