"""UR5e model: FK against an independent DH product and against pybullet."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from kgp.backends.quiet import import_pybullet, quiet
from kgp.errors import ConfigurationError
from kgp.robot import DH_A, DH_ALPHA, DH_D, JOINT_NAMES, LINK_NAMES, UR5E


def dh_tool(q: np.ndarray) -> np.ndarray:
    """Textbook standard-DH product, written independently of kgp.robot."""
    t = np.eye(4)
    for i in range(6):
        ct, st = np.cos(q[i]), np.sin(q[i])
        ca, sa = np.cos(DH_ALPHA[i]), np.sin(DH_ALPHA[i])
        t = t @ np.array(
            [
                [ct, -st * ca, st * sa, DH_A[i] * ct],
                [st, ct * ca, -ct * sa, DH_A[i] * st],
                [0.0, sa, ca, DH_D[i]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
    return t


def test_tool0_at_zero_matches_published_pose():
    np.testing.assert_allclose(UR5E.tool_positions(np.zeros(6)), [-0.8172, -0.2329, 0.0628], atol=1e-9)


def test_fk_matches_dh_on_random_configurations(rng):
    qs = UR5E.sample(rng, 500)
    frames = UR5E.link_frames(qs)
    for q, f in zip(qs, frames):
        np.testing.assert_allclose(f[7], dh_tool(q), atol=1e-9)


def test_fk_batch_equals_single(rng):
    qs = UR5E.sample(rng, 20)
    batch = UR5E.link_frames(qs)
    for q, f in zip(qs, batch):
        np.testing.assert_array_equal(UR5E.link_frames(q), f)


def test_fk_base_offset_translates_every_frame(rng):
    qs = UR5E.sample(rng, 10)
    base = np.array([0.3, -0.2, 0.5])
    np.testing.assert_allclose(UR5E.link_frames(qs, base)[..., :3, 3], UR5E.link_frames(qs)[..., :3, 3] + base, atol=1e-12)


def test_fk_matches_pybullet_urdf(rng):
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        with quiet(1):
            body = p.loadURDF(str(UR5E.urdf_path), useFixedBase=True, physicsClientId=client)
        names = [p.getJointInfo(body, j, physicsClientId=client)[1].decode() for j in range(6)]
        assert tuple(names) == JOINT_NAMES
        for q in UR5E.sample(rng, 100):
            p.resetJointStatesMultiDof(body, list(range(6)), [[v] for v in q], physicsClientId=client)
            frames = UR5E.link_frames(q)
            for link in range(7):
                state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
                rotation = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
                np.testing.assert_allclose(state[4], frames[link + 1, :3, 3], atol=1e-6)
                np.testing.assert_allclose(rotation, frames[link + 1, :3, :3], atol=1e-6)
        assert p.getJointInfo(body, 6, physicsClientId=client)[12].decode() == LINK_NAMES[7] == "tool0"
    finally:
        p.disconnect(physicsClientId=client)


def test_shipped_urdf_is_the_generators_output():
    """Regenerate with: python tools/make_ur5e_urdf.py"""
    sys.path.insert(0, str(REPO / "tools"))
    try:
        from make_ur5e_urdf import urdf_text
    finally:
        sys.path.pop(0)
    assert UR5E.urdf_path.read_text() == urdf_text()


@pytest.mark.parametrize(
    "bad",
    [[0.0] * 5, [0.0] * 7, [0.0, 0.0, float("nan"), 0.0, 0.0, 0.0], [4.0, 0, 0, 0, 0, 0], "abc"],
)
def test_validate_rejects_bad_configurations(bad):
    with pytest.raises(ConfigurationError):
        UR5E.validate(bad)


def test_import_is_silent():
    out = subprocess.run(
        [sys.executable, "-c", "import kgp.collision, kgp.backends.quiet; kgp.backends.quiet.import_pybullet()"],
        capture_output=True, text=True, check=True,
    )
    assert out.stdout == "" and out.stderr == ""
