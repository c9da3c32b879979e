"""The standard-URDF twin of the UR5e (src/kgp/assets/ur5e_standard.urdf), read by yourdfpy."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from conftest import urdf_generator as generator
from kgp.robot import BASE_SHAPE, CAPSULES, JOINT_NAMES, LINK_NAMES, UR5E

yourdfpy = pytest.importorskip("yourdfpy")  # the test extra

STANDARD = Path(str(resources.files("kgp") / "assets" / "ur5e_standard.urdf"))




@pytest.fixture(scope="module")
def urdf():
    return yourdfpy.URDF.load(str(STANDARD), load_meshes=False, build_collision_scene_graph=False,
                              load_collision_meshes=False)


def test_shipped_files_are_the_generators_output():
    """Regenerate both with: python tools/make_ur5e_urdf.py"""
    make = generator()
    assert STANDARD.read_text() == make.urdf_text(standard=True)
    assert UR5E.urdf_path.read_text() == make.urdf_text()  # pybullet's is unchanged
    assert "<capsule" not in STANDARD.read_text() and "<capsule" in UR5E.urdf_path.read_text()


def test_yourdfpy_loads_every_link_joint_and_shape(urdf):
    assert list(urdf.link_map) == list(LINK_NAMES)
    assert urdf.actuated_joint_names == list(JOINT_NAMES)
    shapes = {link: urdf.link_map[link].collisions for link in LINK_NAMES}
    assert sum(len(s) for s in shapes.values()) == 1 + 3 * len(CAPSULES)
    assert len(shapes[BASE_SHAPE.link]) == 1 and shapes[BASE_SHAPE.link][0].geometry.cylinder is not None
    for link in LINK_NAMES[1:]:
        expected = 3 * sum(c.link == link for c in CAPSULES)
        assert len(shapes[link]) == expected == len(urdf.link_map[link].visuals)


def test_each_capsule_is_a_cylinder_between_two_spheres_of_its_radius(urdf):
    """The same geometry: the cylinder's axis runs from p0 to p1, spheres sit on both ends."""
    for link in LINK_NAMES[1:]:
        shapes = urdf.link_map[link].collisions
        capsules = [c for c in CAPSULES if c.link == link]
        for k, capsule in enumerate(capsules):
            cylinder, first, second = shapes[3 * k: 3 * k + 3]
            assert cylinder.geometry.cylinder.radius == pytest.approx(capsule.radius, abs=1e-12)
            origin = cylinder.origin
            half = origin[:3, 2] * cylinder.geometry.cylinder.length / 2
            ends = sorted([tuple(origin[:3, 3] - half), tuple(origin[:3, 3] + half)])
            expected = sorted([capsule.p0, capsule.p1])
            assert np.allclose(ends, expected, atol=1e-9)
            for sphere, centre in ((first, capsule.p0), (second, capsule.p1)):
                assert sphere.geometry.sphere.radius == pytest.approx(capsule.radius, abs=1e-12)
                assert np.allclose(sphere.origin[:3, 3], centre, atol=1e-12)


def test_its_forward_kinematics_is_kgps(urdf, rng):
    for q in UR5E.sample(rng, 200):
        urdf.update_cfg(q)
        frames = UR5E.link_frames(q)
        for i, link in enumerate(LINK_NAMES):
            transform = urdf.get_transform(link, "base_link")
            assert np.abs(transform[:3, 3] - frames[i, :3, 3]).max() <= 1e-9
            assert np.abs(transform[:3, :3] - frames[i, :3, :3]).max() <= 1e-9
