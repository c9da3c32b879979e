"""The bounded prediction (kgp.simulate.prediction) and the separation kernel (kgp.simulate.separation):
distances that agree with the checker, a reachable set that holds the true arm, and a loop that keeps
a moving robot out of it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scenario import GOAL, START, WORKSPACE, crossing_motion

from kgp.collision import CollisionChecker
from kgp.planner.registry import make_replanner
from kgp.simulate import SimulationConfig, simulate
from kgp.simulate.prediction import BoundedPrediction
from kgp.simulate.scene import ArmScene
from kgp.simulate.separation import Separation, arm_axes
from standin import StepToward

#: The crossing's hand moves at up to 1.98 m/s: every capsule gets the hand's bound here.
BOUNDED = SimulationConfig(episode_time_s=6.0, timed=True, prediction="bounded", sensing_noise_m=0.01,
                           sensing_latency_s=0.1, body_speed_m_s=2.0)


@pytest.fixture(scope="module")
def checker():
    with CollisionChecker(WORKSPACE) as made:
        yield made


def _states(rng, count: int) -> np.ndarray:
    """Configurations around the robot's swing in front of the worker."""
    return START + rng.uniform(0, 1, (count, 1)) * (GOAL - START) + rng.normal(0, 0.4, (count, 6))


@pytest.mark.parametrize("tool", [None, "robotiq-2f85-open"])
def test_the_separation_agrees_with_the_checker(checker, rng, tool):
    """Among states clear of the boxes, a state touches the arm exactly where its distance to it is <= 0;
    with a tool on the flange its capsules count too (the checker packs them with the robot's): the
    distance is never more than the bare robot's, and less where the tool is nearest."""
    motion = crossing_motion(leave_at=2.0)
    qs = _states(rng, 400)
    poses = motion.at(rng.uniform(0.0, 3.0, len(qs)))
    bare = Separation(checker).to_poses(qs, poses).min(axis=1)
    if tool is not None:
        from kgp.world.tool import get_tool

        checker = CollisionChecker(dataclasses.replace(WORKSPACE, tool=get_tool(tool)))
    distance = Separation(checker).to_poses(qs, poses).min(axis=1)
    static = checker.with_human(None).is_valid_batch(qs)
    touching = np.array([checker.first_invalid_among(q[None], pose[None]) is not None for q, pose in zip(qs, poses)])
    assert np.array_equal(touching[static], distance[static] <= 0)
    assert touching[static].any() and (~touching[static]).any()  # both kinds drawn
    if tool is not None:
        assert np.all(distance <= bare + 1e-12) and np.any(distance < bare - 1e-3)
        checker.close()


def test_the_reachable_set_holds_the_true_arm(checker, rng):
    """Noise 1 cm, latency 0.1 s, a motion within the speed bounds: at any later time the true arm is no
    closer to any state than the sensed one less the growth, so a state outside the set is clear of it."""
    motion = crossing_motion(leave_at=2.0)
    speeds = np.linalg.norm(np.diff(motion.joints, axis=0), axis=-1) / np.diff(motion.times)[:, None]
    assert speeds.max() < BOUNDED.body_speed_m_s  # the bound holds for this motion
    prediction = BoundedPrediction(ArmScene(checker, motion), BOUNDED, seed=5)
    separation = Separation(checker)
    for t in rng.uniform(0.0, 3.0, 12):
        prediction.observe(float(t))
        qs = _states(rng, 50)
        later = t + rng.uniform(0.0, 0.8, len(qs))
        sensed = separation.to_axes(qs, prediction.axes)
        true = separation.to_poses(qs, motion.at(later))
        assert np.all(true >= sensed - prediction.growth(later) - 1e-9)
        outside = np.array([prediction.first_reached(q[None], np.array([s])) is None for q, s in zip(qs, later)])
        assert all(checker.first_invalid_among(q[None], motion.at(np.array([s]))) is None
                   for q, s in zip(qs[outside], later[outside]))


def test_the_shipped_motion_keeps_to_the_default_speed_bounds():
    """Every point of every capsule's axis of workspaces/dynamic/ws01-worker.csv moves no faster than the
    bound the default bounded prediction gives that capsule (upper arm and forearm 1.6 m/s, hand 2.0 m/s):
    the reachable set's proof covers the shipped motion. Checked at 8 times the motion's rate (between
    samples the joints are interpolated linearly, so the axes' ends are not)."""
    from conftest import SHIPPED
    from kgp.human import load_scene_with_arm

    scene, motion, _path = load_scene_with_arm(SHIPPED / "dynamic" / "ws01-worker.yaml")
    config = SimulationConfig(timed=True, prediction="bounded")
    bounds = np.array([config.body_speed_m_s, config.body_speed_m_s, config.hand_speed_m_s])
    times = np.linspace(motion.start, motion.end, 8 * (len(motion) - 1) + 1)
    axes = arm_axes(scene.human.lengths, motion.at(times))  # (T, 3, 2, 3)
    speeds = np.linalg.norm(np.diff(axes, axis=0), axis=-1).max(axis=-1) / np.diff(times)[:, None]  # (T-1, 3)
    assert np.all(speeds.max(axis=0) <= bounds), speeds.max(axis=0)


def test_a_bounded_robot_never_touches_the_arm_while_moving(checker):
    """The hand reaching into the swing and leaving: the robot that knows only the sensed pose moves, never
    touches the arm while moving and keeps a positive separation; the one that knows the motion reaches the
    goal. (Near the hand at rest over the table, 0.27 m from the swing, no stop is short enough for a hand
    that may move at 2 m/s: the bounded robot waits there, as speed and separation monitoring would.)"""
    from kgp.bench.dynamic import contact_classes

    motion = crossing_motion(leave_at=1.5)
    planner = make_replanner("kg-b", model=StepToward())
    # 5 mm and 30 ms: with 1 cm and 0.1 s the hand resting 0.4 m away already holds the robot still
    config = dataclasses.replace(BOUNDED, sensing_noise_m=0.005, sensing_latency_s=0.03, episode_time_s=3.0,
                                 replan_time_s=0.01)
    result = simulate(checker, motion, START, GOAL, planner, config, seed=3)
    assert contact_classes(result)["contacts_moving"] == 0 and result.contacts == 0
    assert result.min_separation_m > 0 and result.moving.any() and result.joint_path_rad > 0.1
    # the known prediction reaches the goal in 3-4 s of simulated time, depending on the re-plans' measured times
    # (--timed): 6 s, so that the outcome does not depend on the machine's speed
    known = simulate(checker, motion, START, GOAL, planner, dataclasses.replace(config, prediction="known", episode_time_s=6.0),
                     seed=3)
    assert known.status == "reached" and known.contacts == 0 and known.min_separation_m > 0


def test_the_bounded_prediction_needs_timed_execution():
    from kgp.errors import InputError

    with pytest.raises(InputError, match="timed"):
        SimulationConfig(prediction="bounded")
    with pytest.raises(InputError, match="prediction"):
        SimulationConfig(timed=True, prediction="psychic")
