"""Timed execution (SimulationConfig(timed=True)): the robot follows the Ruckig-timed trajectory,
brakes within the acceleration limit before a re-plan, and can go back the way it came."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
import pytest
from scenario import GOAL, START, WORKSPACE, crossing_motion

from kgp.collision import CollisionChecker
from kgp.planner.registry import make_replanner
from kgp.simulate import SimulationConfig, simulate
from kgp.simulate.motion import Motion, back_along, brake
from kgp.trajectory import Limits, distance_to_polyline
from standin import StepToward

if TYPE_CHECKING:  # imported where it is used, in random_crossing
    from kgp.human import HumanMotion

CONFIG = SimulationConfig(episode_time_s=8.0, timed=True)
LIMITS = Limits.ur5e()


@pytest.fixture(scope="module")
def checker():
    with CollisionChecker(WORKSPACE) as made:
        yield made


def run(checker, motion, name="kg-b", **config):
    planner = make_replanner(name, model=StepToward())
    return simulate(checker, motion, START, GOAL, planner, dataclasses.replace(CONFIG, **config), seed=3)


def assert_within_limits(result, config=CONFIG):
    """Tick to tick: no joint faster than its limit, and the second differences of a motion whose
    acceleration stays within the limit (velocity continuous: braking starts from the current one)."""
    dt = config.dt
    q = result.configurations
    assert np.all(np.abs(np.diff(q, axis=0)) <= LIMITS.velocity_array * dt * (1 + 1e-9))
    assert np.all(np.abs(np.diff(q, 2, axis=0)) <= LIMITS.acceleration_array * dt**2 * (1 + 1e-9) + 1e-12)


def test_free_motion_follows_the_timed_path_and_stops_at_the_goal(checker):
    """The hand stays over the table: the robot accelerates, coasts at pi rad/s and stops exactly at the goal."""
    motion = crossing_motion(duration=8.0)
    motion = dataclasses.replace(motion, joints=np.repeat(motion.joints[:1], len(motion.times), axis=0))
    result = run(checker, motion)
    assert result.status == "reached" and result.contacts == 0
    assert np.array_equal(result.configurations[-1], GOAL)
    assert_within_limits(result)
    # a 2 rad single-joint swing: bang-coast-bang, pi/5 + 2/pi = 1.26 s, to the next tick
    assert result.time_to_goal_s == pytest.approx(np.pi / 5 + 2 / np.pi, abs=CONFIG.dt + 1e-9)
    assert distance_to_polyline(result.configurations, np.stack([START, GOAL])).max() <= 1e-9


def test_a_hand_in_the_swing_makes_it_brake_and_avoid_it_where_the_blind_robot_hits(checker):
    motion = crossing_motion(leave_at=2.0)
    blind = run(checker, motion, replan=False)
    assert blind.status == "collision" and blind.contacts > 0
    waited = run(checker, motion)
    assert waited.status == "reached" and waited.contacts == 0
    # it asked for new plans, and stood still, went back or took another way meanwhile
    assert waited.replans and (not waited.moving[1:].all() or waited.plan_ids.max() >= 1)
    assert waited.time_to_goal_s > blind.time_to_goal_s
    for result in (blind, waited):
        assert_within_limits(result)
    assert distance_to_polyline(blind.configurations, np.stack([START, GOAL])).max() <= 1e-9


def test_braking_stops_on_the_segment_within_the_acceleration_limit(rng):
    rate = 300.0
    for _ in range(20):
        path = np.cumsum(rng.uniform(-0.6, 0.6, (3, 6)), axis=0)
        motion = Motion.of_path(path, LIMITS, rate)
        k = int(rng.integers(1, len(motion) - 1))
        stop = brake(motion, k, LIMITS, rate)
        assert np.array_equal(stop.positions[0], motion.positions[k]) and not stop.velocities[-1].any()
        assert distance_to_polyline(stop.positions, path).max() <= 1e-9
        v = np.vstack([motion.velocities[k:k + 1], stop.velocities])
        assert np.all(np.abs(np.diff(stop.positions, axis=0)) <= LIMITS.velocity_array / rate + 1e-12)
        # the velocity falls by at most the acceleration limit per sample
        assert np.all(np.abs(np.diff(v[1:], axis=0)) <= LIMITS.acceleration_array / rate * (1 + 1e-9))
        # it stops no later than the plan would: before the end of the current segment
        j = motion.segment(k)
        end = motion.stops[j] if j < len(motion.stops) else len(motion) - 1
        assert len(stop) - 1 <= end - k + 1
    rest = brake(Motion.rest(np.zeros(6)), 0, LIMITS, rate)
    assert len(rest) == 1


def test_the_way_back_follows_the_executed_path():
    trail = [np.zeros(6), np.full(6, 0.3), np.array([0.3, 0.3, 0.3, 0.8, 0.3, 0.3])]
    q_stop = np.array([0.3, 0.3, 0.3, 0.9, 0.3, 0.3])
    back = back_along(trail, q_stop, 0.9)
    assert np.array_equal(back[0], q_stop)
    assert distance_to_polyline(back, np.vstack([trail, q_stop[None]])).max() <= 1e-12
    lengths = np.max(np.abs(np.diff(back, axis=0)), axis=1)
    assert lengths.sum() == pytest.approx(0.9)
    assert len(back_along(trail, q_stop, 10.0)) == 4 and np.array_equal(back_along(trail, q_stop, 10.0)[-1], trail[0])


def test_timed_config_is_validated():
    from kgp.errors import InputError

    with pytest.raises(InputError, match="velocity_scale"):
        SimulationConfig(timed=True, velocity_scale=0.0)
    with pytest.raises(InputError, match="retreat_rad"):
        SimulationConfig(timed=True, retreat_rad=-1.0)


def random_crossing(rng) -> HumanMotion:
    """The hand reaching, at a random time and speed, into a random point of the robot's swing (its
    wrist or its elbow there), staying a while or for good."""
    from scenario import ARM, REST

    from kgp.human import HumanMotion, arm_poses, minimum_jerk
    from kgp.robot import UR5E

    where = START + rng.uniform(0.15, 0.85) * (GOAL - START)
    target = UR5E.joint_positions(where, WORKSPACE.base)[int(rng.choice([3, 4]))]
    t = np.arange(0.0, 8.0, 1 / 30)
    begin, reach = rng.uniform(0.0, 0.3), rng.uniform(0.3, 0.7)
    s = minimum_jerk((t - begin) / reach)
    if rng.random() < 0.7:
        s = s - minimum_jerk((t - begin - reach - rng.uniform(0.3, 2.0)) / reach)
    hands = REST + s[:, None] * (target - REST)
    return HumanMotion(t, arm_poses(ARM, hands, np.radians(25.0), np.array([0.0, -1.0, 0.0])))


@pytest.mark.parametrize("name", ["kg-b", "rrtconnect"])
def test_with_the_braking_rule_no_contact_happens_while_the_robot_moves(checker, name):
    """Seeded hands reaching into the swing: the re-planning robot touches the arm only while standing
    still (each contact tick is classified), within the joint limits; the blind kg-b robot runs into
    it while moving (so the classification does find moving contacts)."""
    from kgp.bench.dynamic import contact_classes
    from kgp.contract.ompl import seed_ompl

    seed_ompl(14)  # RRTConnect's paths then do not depend on the tests that ran before
    rng = np.random.default_rng(14)
    moving_blind = 0
    for _ in range(4):
        motion = random_crossing(rng)
        blind, safe = run(checker, motion, name, replan=False), run(checker, motion, name)
        for result in (blind, safe):
            classes = contact_classes(result)
            assert classes["contacts_moving"] + classes["contacts_holding"] == result.contacts
            assert_within_limits(result)
        assert contact_classes(safe)["contacts_moving"] == 0
        assert not np.any(safe.contact_ticks & safe.moving)
        moving_blind += contact_classes(blind)["contacts_moving"]
    if name == "kg-b":
        # its stand-in plans the straight swing, so the blind robot meets the hand while moving; an
        # RRTConnect path may go round the hand's way in by chance
        assert moving_blind > 0


def test_the_look_ahead_picks_states_one_resolution_apart(rng):
    """Seeded random walks: the first and last states are picked, each picked state is at least the resolution
    (max-norm) from the one picked before it, and every state skipped is within it of the last one picked."""
    from kgp.simulate.motion import resolution_picks

    for n in (1, 2, 7, 400):
        positions = np.cumsum(rng.normal(0, 0.006, (n, 6)) * (rng.random((n, 1)) < 0.7), axis=0)
        picks = resolution_picks(positions, 0.01)
        assert picks[0] == 0 and picks[-1] == n - 1 and np.all(np.diff(picks) > 0)
        steps = np.abs(np.diff(positions[picks[:-1]], axis=0)).max(axis=1) if len(picks) > 2 else np.ones(1)
        assert np.all(steps >= 0.01)
        for i in np.setdiff1d(np.arange(n), picks):
            last = picks[picks < i].max()
            assert np.abs(positions[i] - positions[last]).max() < 0.01
