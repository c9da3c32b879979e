"""The human arm: motion values and CSV files, the synthesiser's properties, workspace /2, pybullet bodies."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from conftest import SHIPPED
from kgp.backends.quiet import import_pybullet
from kgp.errors import MotionError, WorkspaceError
from kgp.files.formats import MOTION_COLUMNS
from kgp.human import (
    HumanArm,
    HumanMotion,
    add_arm,
    arm_poses,
    default_arm,
    minimum_jerk,
    read_motion_csv,
    segment_lengths,
    set_arm_pose,
    synthesize_motion,
    table_top,
    write_motion_csv,
)
from kgp.world.workspace import Workspace, load_workspace, save_workspace

SEEDS = (0, 1, 2, 3, 4)


@pytest.fixture(scope="module")
def cell() -> Workspace:
    return load_workspace(SHIPPED / "train" / "ws01.yaml")


@pytest.fixture(scope="module")
def motions(cell) -> dict[int, tuple[HumanArm, HumanMotion]]:
    arm = default_arm(cell)
    return {seed: (arm, synthesize_motion(cell, arm, seed, duration=30.0)) for seed in SEEDS}


def random_motion(rng, samples: int = 20) -> HumanMotion:
    return HumanMotion(times=np.cumsum(rng.uniform(0.01, 0.1, samples)), joints=rng.normal(0.0, 0.5, (samples, 4, 3)))


# --- values and files ---------------------------------------------------------------------
def test_csv_round_trip_is_exact(tmp_path, rng):
    motion = random_motion(rng)
    write_motion_csv(motion, tmp_path / "m.csv")
    assert (tmp_path / "m.csv").read_text().splitlines()[0] == ",".join(MOTION_COLUMNS)
    back = read_motion_csv(tmp_path / "m.csv")
    np.testing.assert_array_equal(back.times, motion.times)
    np.testing.assert_array_equal(back.joints, motion.joints)


def test_at_interpolates_linearly_and_clamps(rng):
    motion = random_motion(rng)
    for i in range(len(motion)):
        np.testing.assert_allclose(motion.at(motion.times[i]), motion.joints[i], atol=1e-12)
    w = rng.uniform(0, 1, 10)
    i = rng.integers(0, len(motion) - 1, 10)
    t = (1 - w) * motion.times[i] + w * motion.times[i + 1]
    expected = (1 - w)[:, None, None] * motion.joints[i] + w[:, None, None] * motion.joints[i + 1]
    np.testing.assert_allclose(motion.at(t), expected, atol=1e-12)
    np.testing.assert_array_equal(motion.at(motion.start - 5.0), motion.joints[0])
    np.testing.assert_array_equal(motion.at(motion.end + 5.0), motion.joints[-1])
    assert motion.at(0.3).shape == (4, 3) and motion.at([0.1, 0.2]).shape == (2, 4, 3)


def test_motion_values_are_validated():
    with pytest.raises(MotionError, match="strictly increase"):
        HumanMotion(times=[0.0, 0.1, 0.1], joints=np.zeros((3, 4, 3)))
    with pytest.raises(MotionError, match=r"shape \(T, 4, 3\)"):
        HumanMotion(times=[0.0, 0.1], joints=np.zeros((2, 3, 3)))
    with pytest.raises(MotionError, match="finite"):
        HumanMotion(times=[0.0, 0.1], joints=np.full((2, 4, 3), np.nan))


HEADER = ",".join(MOTION_COLUMNS)
ROW = ",".join(["0.0"] + ["0.5"] * 12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,shoulder_x\n0,1\n", "line 1: header must be exactly " + HEADER),
        (HEADER + "\n" + ROW.replace("0.5", "abc", 1) + "\n", "line 2: shoulder_x is not a number: 'abc'"),
        (HEADER + "\n" + ROW.replace("0.5", "nan", 1) + "\n", "line 2: shoulder_x is nan; values must be finite"),
        (HEADER + "\n" + ROW + "\n" + ROW + "\n", "line 3: t=0.0 does not come after t=0.0; times must strictly increase"),
        (HEADER + "\n0.0,1,2\n", "line 2: 3 values, expected 13"),
        (HEADER + "\n", "no samples"),
        ("", "empty file"),
    ],
)
def test_csv_errors_are_one_clear_line(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(MotionError) as info:
        read_motion_csv(path)
    assert str(info.value).startswith(str(path)) and message in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_motion_file(tmp_path):
    with pytest.raises(MotionError, match="no such motion file"):
        read_motion_csv(tmp_path / "nope.csv")


# --- the synthesiser ------------------------------------------------------------------------
def test_segment_lengths_hold_at_every_sample(motions):
    for arm, motion in motions.values():
        np.testing.assert_allclose(segment_lengths(motion.joints), np.broadcast_to(arm.lengths, (len(motion), 3)), atol=1e-6)
        np.testing.assert_array_equal(motion.joints[:, 0], np.broadcast_to(arm.shoulder, (len(motion), 3)))


def test_arm_poses_keep_lengths_for_any_hand(rng, cell):
    arm = HumanArm(shoulder=(0.3, -0.85, 0.45), upper_arm=0.33, forearm=0.25, hand=0.17)
    hands = np.asarray(arm.shoulder) + rng.normal(0.0, 0.6, (500, 3))  # many out of reach
    poses = arm_poses(arm, hands, rng.uniform(-1, 2, 500), np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(segment_lengths(poses), np.broadcast_to(arm.lengths, (500, 3)), atol=1e-9)


def test_natural_swivel_puts_the_elbow_below_the_shoulder_hand_line(motions):
    for _arm, motion in motions.values():
        shoulder, elbow, hand = motion.joints[:, 0], motion.joints[:, 1], motion.joints[:, 3]
        s = np.sum((elbow - shoulder) * (hand - shoulder), axis=1) / np.sum((hand - shoulder) ** 2, axis=1)
        on_line = shoulder + s[:, None] * (hand - shoulder)
        assert np.mean(elbow[:, 2] < on_line[:, 2] + 1e-9) > 0.95


def test_the_arm_stays_above_the_table_top_and_out_of_the_boxes(motions, cell):
    top = table_top(cell)
    for arm, motion in motions.values():
        s = np.linspace(0, 1, 11)[None, None, :, None]
        joints = motion.joints
        points = joints[:, :-1, None] + s * (joints[:, 1:, None] - joints[:, :-1, None])  # (T, 3, 11, 3)
        assert np.all(points[..., 2] - np.asarray(arm.radii)[None, :, None] >= top)
        assert np.all(joints[:, 3, 2] >= top + arm.radii[2])
        for box in cell.obstacles:
            assert not np.any(box.contains(points.reshape(-1, 3))), box.name


def test_reaches_follow_minimum_jerk(motions):
    s = np.linspace(0, 1, 2001)
    x = minimum_jerk(s)
    v, a = np.gradient(x, s), np.gradient(np.gradient(x, s), s)
    assert x[0] == 0 and x[-1] == 1 and np.all(np.diff(x) >= 0)
    assert abs(v[0]) < 1e-5 and abs(v[-1]) < 1e-5 and v.max() == pytest.approx(1.875, rel=1e-3)
    assert abs(a[1]) < 0.05 and abs(a[-2]) < 0.05
    for _arm, motion in motions.values():
        hand = motion.joints[:, 3]
        rate = 1.0 / np.diff(motion.times).mean()
        speed = np.linalg.norm(np.diff(hand, axis=0), axis=1) * rate
        moving = speed > 1e-9
        starts = np.flatnonzero(~moving[:-1] & moving[1:]) + 1  # first moving step of a reach
        ends = np.flatnonzero(moving[:-1] & ~moving[1:])  # last moving step
        assert len(starts) >= 5 and moving[0] == False  # noqa: E712 - starts at rest, then reaches
        # Velocity rises from (and falls to) zero: a reach's first and last steps are slow.
        assert np.all(speed[starts] < 0.2 * speed.max()) and np.all(speed[ends] < 0.2 * speed.max())
        assert not moving[-1]  # no reach is cut off at the end
        # Smooth: no jumps in velocity between samples (acceleration below 20 m/s^2).
        accel = np.linalg.norm(np.diff(np.diff(hand, axis=0), axis=0), axis=1) * rate**2
        assert accel.max() < 20.0
        assert 0.2 < speed.max() < 3.0  # a worker's hand, not a robot's


def test_joints_keep_to_the_body_and_hand_speeds(motions):
    """The elbow and wrist within the body's 1.6 m/s, the hand tip within the hand's 2.0 m/s (the bounded
    prediction's ISO/TS 15066 speeds), on every seed: the synthesiser slows a reach that would be faster."""
    from kgp.human.synthesis import BODY_SPEED_M_S, HAND_SPEED_M_S

    for _arm, motion in motions.values():
        speed = np.linalg.norm(np.diff(motion.joints, axis=0), axis=2) / np.diff(motion.times)[:, None]
        assert speed[:, 1:3].max() <= BODY_SPEED_M_S and speed[:, 3].max() <= HAND_SPEED_M_S


def test_some_reaches_enter_the_robots_space(motions, cell):
    base = np.asarray(cell.base)
    for _arm, motion in motions.values():
        near = np.linalg.norm(motion.joints[:, 3, :2] - base[:2], axis=1) < 0.35
        assert near.any()


def test_synthesis_is_deterministic_per_seed(cell, motions):
    arm, motion = motions[0]
    again = synthesize_motion(cell, arm, 0, duration=30.0)
    np.testing.assert_array_equal(again.joints, motion.joints)
    assert not np.array_equal(motions[1][1].joints, motion.joints)


def test_rate_duration_and_empty_cell(make_workspace):
    workspace = make_workspace()  # the table only
    arm = default_arm(workspace)
    motion = synthesize_motion(workspace, arm, 5, duration=4.0, rate=60.0)
    assert len(motion) == 241 and motion.duration == pytest.approx(4.0)
    np.testing.assert_allclose(np.diff(motion.times), 1 / 60.0)
    with pytest.raises(MotionError, match="rate must be in"):
        synthesize_motion(workspace, arm, 0, duration=4.0, rate=10.0)
    with pytest.raises(MotionError, match="duration must be"):
        synthesize_motion(workspace, arm, 0, duration=0.0)


def test_shoulder_inside_an_obstacle_is_refused(make_workspace):
    workspace = make_workspace()
    with pytest.raises(MotionError, match="no pose clear"):
        synthesize_motion(workspace, HumanArm(shoulder=(0.5, 0.0, -0.02)), 0, duration=1.0)


# --- workspace /1 and /2 ----------------------------------------------------------------------
def test_shipped_v1_files_load_and_write_back_unchanged(tmp_path):
    source = SHIPPED / "train" / "ws01.yaml"
    workspace = load_workspace(source)
    assert workspace.human is None
    save_workspace(workspace, tmp_path / "ws01.yaml")
    assert (tmp_path / "ws01.yaml").read_text() == source.read_text()


def test_v2_round_trip_with_a_relative_motion(tmp_path, cell):
    (tmp_path / "motions").mkdir()
    arm = default_arm(cell)
    write_motion_csv(synthesize_motion(cell, arm, 0, duration=2.0), tmp_path / "motions" / "m.csv")
    data = yaml.safe_load(cell.to_yaml())
    data["format"] = "kgp-workspace/2"
    data["human"] = {"shoulder": list(arm.shoulder), "motion": "motions/m.csv"}
    (tmp_path / "w.yaml").write_text(yaml.safe_dump(data))
    loaded = load_workspace(tmp_path / "w.yaml")
    assert loaded.human == HumanArm(shoulder=arm.shoulder, motion=str(tmp_path / "motions" / "m.csv"))
    save_workspace(loaded, tmp_path / "again.yaml")
    written = yaml.safe_load((tmp_path / "again.yaml").read_text())
    assert written["format"] == "kgp-workspace/2" and written["human"]["motion"] == "motions/m.csv"
    assert load_workspace(tmp_path / "again.yaml") == loaded
    read_motion_csv(loaded.human.motion)
    no_human = Workspace(name="x", obstacles=cell.obstacles, robot="ur5e")
    assert no_human.to_dict()["format"] == "kgp-workspace/1" and "human" not in no_human.to_dict()


def v2(**human):
    return {"format": "kgp-workspace/2", "name": "w", "obstacles": [], "human": {"shoulder": [0.3, -0.85, 0.45], **human}}


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({**v2(), "format": "kgp-workspace/1"}, "the human section needs format 'kgp-workspace/2'"),
        ({**v2(), "format": "kgp-workspace/9"}, "format must be 'kgp-workspace/1' or 'kgp-workspace/2'"),
        ({**v2(), "human": [1, 2]}, "human must be a mapping with keys shoulder"),
        ({**v2(), "human": {"upper_arm": 0.3}}, "human: missing key(s) shoulder"),
        (v2(elbow=[1, 2, 3]), "human: unknown key(s) elbow; allowed: shoulder, upper_arm"),
        (v2(shoulder=[0, 0]), "human.shoulder must be a list of 3 finite numbers [m]"),
        (v2(forearm=0.0), "human.forearm must be a length in [0.05, 1.0] m, got 0.0"),
        (v2(hand="long"), "human.hand must be a length in"),
        (v2(radii=[0.05, 0.5, 0.04]), "human.radii must be 3 numbers in [0.005, 0.15] m"),
        (v2(side="middle"), "human.side must be one of right, left"),
        (v2(motion="missing.csv"), "human.motion: no such motion file"),
        (v2(motion=3), "human.motion must be a path to a motion CSV"),
        ({**v2(), "colour": "red"}, "unknown key(s) colour; allowed: format, name, robot, base, obstacles, human"),
    ],
)
def test_invalid_human_sections_name_file_field_and_rule(tmp_path, data, message):
    path = tmp_path / "ws.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(WorkspaceError) as info:
        load_workspace(path)
    assert str(info.value).startswith(str(path)) and message in str(info.value)


# --- pybullet bodies --------------------------------------------------------------------------
def test_capsule_bodies_follow_the_joints(rng):
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        arm = HumanArm(shoulder=(0.0, 0.0, 0.5))
        bodies = add_arm(client, arm)
        probe = p.createMultiBody(0.0, p.createCollisionShape(p.GEOM_SPHERE, radius=0.001, physicsClientId=client), physicsClientId=client)
        for _ in range(20):
            hand = np.asarray(arm.shoulder) + rng.normal(0, 0.4, 3)
            joints = arm_poses(arm, hand[None], rng.uniform(0, 1), np.array([1.0, 0.0, 0.0]))[0]
            set_arm_pose(client, bodies, joints)
            for i, body in enumerate(bodies):
                a, b = joints[i], joints[i + 1]
                for point, inside in (((a + b) / 2, True), (b + (b - a) / np.linalg.norm(b - a) * (arm.radii[i] + 0.01), False)):
                    p.resetBasePositionAndOrientation(probe, point.tolist(), [0, 0, 0, 1], physicsClientId=client)
                    distance = p.getClosestPoints(body, probe, 1.0, physicsClientId=client)[0][8]
                    if inside:
                        assert distance == pytest.approx(-arm.radii[i] - 0.001, abs=1e-4)
                    else:
                        assert distance == pytest.approx(0.01 - 0.001, abs=1e-4)
    finally:
        p.disconnect(physicsClientId=client)


def test_arm_values_are_validated():
    assert HumanArm(shoulder=(0, 0, 1)).reach == pytest.approx(0.76)
    with pytest.raises(WorkspaceError, match="human.side"):
        HumanArm(shoulder=(0, 0, 1), side="both")
    with pytest.raises(WorkspaceError, match="human must be a HumanArm"):
        Workspace(name="w", human={"shoulder": [0, 0, 0]}, robot="ur5e")
    assert math.isclose(float(minimum_jerk(0.5)), 0.5)
