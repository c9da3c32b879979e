"""The control loop on a constructed crossing (tests/simulate/scenario.py) and on seeded random episodes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scenario import GOAL, START, WORKSPACE, crossing_motion

from conftest import SHIPPED
from kgp.bench.dynamic import make_episodes
from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.human import default_arm, synthesize_motion
from kgp.planner.registry import make_replanner
from kgp.simulate import SimulationConfig, simulate
from kgp.simulate.episode import advance, sample_along
from kgp.world.workspace import load_workspace
from standin import StepToward

CONFIG = SimulationConfig(episode_time_s=8.0)


@pytest.fixture(scope="module")
def checker():
    with CollisionChecker(WORKSPACE) as made:
        yield made


def run(checker, motion, name="kg-b", replan=True, **config):
    planner = make_replanner(name, model=StepToward())
    return simulate(checker, motion, START, GOAL, planner, dataclasses.replace(CONFIG, replan=replan, **config), seed=3)


def assert_speed_bounded(result, config=CONFIG):
    steps = np.abs(np.diff(result.configurations, axis=0))
    assert np.all(steps <= config.speed_rad_s * config.dt * (1 + 1e-9))


def assert_reached_cleanly(result):
    assert result.status == "reached" and result.success and result.contacts == 0
    assert np.array_equal(result.configurations[0], START) and np.array_equal(result.configurations[-1], GOAL)
    assert result.time_to_goal_s == pytest.approx(result.times[-1] - result.t0)


def test_the_blind_baseline_pushes_the_arm_where_kg_b_waits_for_it(checker):
    """The hand pauses in the swing for 1.2 s: following the plan blindly hits it; kg-b re-plans, holds, goes on."""
    motion = crossing_motion(leave_at=2.0)
    blind = run(checker, motion, replan=False)
    assert blind.status == "collision" and blind.contacts > 0 and not blind.replans
    assert 0.6 < blind.first_contact_s < 1.4  # where the hand meets the swing
    waited = run(checker, motion)
    assert_reached_cleanly(waited)
    assert waited.replans and not waited.moving[1:].all()  # it asked for new plans and held position meanwhile
    assert waited.time_to_goal_s > blind.time_to_goal_s
    for result in (blind, waited):
        assert_speed_bounded(result)


def test_kg_hybrid_detours_around_a_hand_that_stays(checker):
    """The hand stays in the swing: waiting never ends, a re-planned path around it does."""
    motion = crossing_motion(duration=30.0)
    assert run(checker, motion, replan=False).status == "collision"
    detour = run(checker, motion, name="kg-hybrid", replan_time_s=1.0, episode_time_s=30.0)  # time for any detour
    assert_reached_cleanly(detour)
    assert any(r.success for r in detour.replans) and detour.plan_ids.max() >= 1
    assert_speed_bounded(detour)
    stuck = run(checker, motion, episode_time_s=3.0)  # kg-b's stand-in walks into the hand: no detour, no contact
    assert stuck.status == "timeout" and stuck.contacts == 0


def test_a_local_replan_rejoins_the_path_past_the_hand(checker):
    """With rejoin on, the detour is a short plan to the straight path past the hand; off, a plan to the goal."""
    motion = crossing_motion(duration=30.0)
    # a wall-clock budget: on a loaded machine the RRTConnect detour is simplified less and
    # takes longer to drive, so the episode gets time enough for any detour
    local = run(checker, motion, name="kg-hybrid", replan_time_s=1.0, episode_time_s=30.0)
    assert_reached_cleanly(local)
    assert "local" in {r.scope for r in local.replans if r.success}
    full = run(checker, motion, name="kg-hybrid", replan_time_s=1.0, rejoin=False, episode_time_s=30.0)
    assert_reached_cleanly(full)
    assert {r.scope for r in full.replans} <= {"full", "none"}


def test_the_rejoin_point_lies_past_the_blocked_stretch(checker):
    from kgp.simulate.scene import ArmScene

    motion = crossing_motion()
    scene = ArmScene(checker, motion)
    path = np.stack([START, GOAL])
    t = 1.5  # the hand lies on the swing's middle
    config = dataclasses.replace(CONFIG, rejoin_clear_rad=0.2)
    rest = scene.rejoin(path, t, config)
    assert rest is not None and np.array_equal(rest[-1], GOAL)
    states, distances = sample_along(path, checker.resolution)
    at_t = checker.with_human(motion.at(t))
    clear = np.array([at_t.is_valid(q) for q in states])
    rejoin_at = np.max(np.abs(rest[0] - START))  # arc length along this one-segment path
    first_blocked = distances[np.argmin(clear)]
    assert not clear.all() and rejoin_at > first_blocked
    stretch = (distances > rejoin_at - 0.2 + 1e-6) & (distances <= rejoin_at + 1e-9)
    assert clear[stretch].all() and stretch.sum() >= 19
    assert scene.rejoin(path, 0.0, dataclasses.replace(config, lookahead_s=0.0)) is None  # the hand at rest: nothing blocked


def test_replan_latencies_are_recorded(checker):
    result = run(checker, crossing_motion(leave_at=2.0))
    latencies = result.replan_latencies_s
    assert len(latencies) == len(result.replans) > 0
    assert np.all(np.isfinite(latencies)) and np.all(latencies > 0) and result.initial_plan_s > 0
    assert all(t0 <= r.time_s <= result.times[-1] for r in result.replans for t0 in [result.t0])
    assert len(result.planning_latencies_s) == len(latencies) + 1


def test_the_checker_is_not_changed_by_an_episode(checker):
    armed = checker.with_human(crossing_motion().at(1.5))
    pose = armed.human_joints.copy()
    run(armed, crossing_motion(leave_at=2.0))
    np.testing.assert_array_equal(armed.human_joints, pose)  # the episode's poses went to the checks as values
    assert checker.human_joints is None


@pytest.fixture(scope="module")
def random_episodes():
    """Seeded episodes on a shipped workspace with the default worker's synthesised motion."""
    cell = load_workspace(SHIPPED / "train" / "ws01.yaml")
    cell = dataclasses.replace(cell, human=default_arm(cell))
    motion = synthesize_motion(cell, cell.human, seed=4, duration=20.0)
    with CollisionChecker(cell) as made:
        yield made, motion, make_episodes(made, motion, 3, seed=5)


def test_random_episodes_are_deterministic_and_speed_bounded(random_episodes):
    checker, motion, episodes = random_episodes
    assert [e.t0 for e in make_episodes(checker, motion, 3, seed=5)] == [e.t0 for e in episodes]
    # a re-plan budget no call reaches: whether one finishes in time must not depend on the machine
    config = SimulationConfig(episode_time_s=6.0, speed_rad_s=1.5, replan_time_s=2.0)
    statuses = []
    for episode in episodes:
        results = [simulate(checker, motion, episode.start, episode.goal, make_replanner("kg-b", model=StepToward()), config,
                            t0=episode.t0, seed=episode.seed) for _ in range(2)]
        assert results[0].status == results[1].status
        assert np.array_equal(results[0].configurations, results[1].configurations)
        assert np.array_equal(results[0].contact_ticks, results[1].contact_ticks)
        assert_speed_bounded(results[0], config)
        assert np.array_equal(results[0].configurations[0], episode.start)
        statuses.append(results[0].status)
        if results[0].success:
            assert np.array_equal(results[0].configurations[-1], episode.goal)
    assert set(statuses) <= {"reached", "collision", "timeout", "plan-failed"}


def test_following_a_path_bounds_every_joint_step(rng):
    """Seeded random polylines: advancing d moves no joint by more than d, and the end is hit exactly."""
    for _ in range(50):
        path = np.cumsum(rng.uniform(-0.5, 0.5, (int(rng.integers(2, 6)), 6)), axis=0)
        d = float(rng.uniform(0.0, 0.4))
        moved = advance(path, d)
        assert np.abs(moved[0] - path[0]).max() <= d + 1e-12
        assert np.array_equal(advance(path, 1e6)[0], path[-1])
        states, distances = sample_along(path, 0.01)
        assert np.abs(np.diff(np.vstack([path[:1], states]), axis=0)).max() <= 0.01 + 1e-12
        assert np.array_equal(states[-1], path[-1]) and np.all(np.diff(distances) > 0)


def test_config_says_what_is_allowed():
    with pytest.raises(InputError, match=r"rate_hz must be a number in \[1, 1000\]"):
        SimulationConfig(rate_hz=0)
    assert SimulationConfig().dt == pytest.approx(1 / 30)
