"""Leaving before the bound traps the robot (kgp.simulate.escape) and the classification of holding contacts
(kgp.simulate.holds): the restart distance agrees with the reachable set, escapes and ways out count only when
taken, and a robot whose start the arm sits on is classified as having no way out."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scenario import ARM, GOAL, START, WORKSPACE, crossing_motion

from kgp.collision import CollisionChecker
from kgp.planner.registry import make_replanner
from kgp.simulate import SimulationConfig, simulate
from kgp.simulate.holds import classify_hold
from kgp.simulate.prediction import BoundedPrediction
from kgp.simulate.scene import ArmScene
from kgp.simulate.separation import Separation
from standin import StepToward

BOUNDED = SimulationConfig(episode_time_s=3.0, timed=True, prediction="bounded", replan_time_s=0.01)


@pytest.fixture(scope="module")
def checker():
    with CollisionChecker(WORKSPACE) as made:
        yield made


@pytest.mark.parametrize("noise, latency", [(0.0, 0.0), (0.01, 0.05)])
def test_the_restart_slack_is_where_the_reachable_set_lets_a_robot_at_rest_be(checker, rng, noise, latency):
    """Seeded states near the swing, the heading standing still (one sensing): a state has restart slack <= 0
    exactly where the reachable set covers it three ticks after the sensing (one tick later: clear)."""
    config = dataclasses.replace(BOUNDED, sensing_noise_m=noise, sensing_latency_s=latency)
    motion = crossing_motion(leave_at=2.0)
    static = checker.with_human(None)
    seen = []
    for t in rng.uniform(0.3, 2.5, 6):
        prediction = BoundedPrediction(ArmScene(checker, motion), config, seed=2)
        prediction.observe(float(t))  # one sensing: the heading stands still
        qs = START + rng.uniform(0, 1, (60, 1)) * (GOAL - START) + rng.normal(0, 0.8, (60, 6))
        qs = qs[static.is_valid_batch(qs)]
        slack = prediction.restart_slack(qs, np.full(len(qs), t))
        at_restart = t + 3 * config.dt  # sensed at t - latency: its reach grows over the latency and three ticks
        reached = np.array([prediction.first_reached(q[None], np.array([at_restart])) is not None for q in qs])
        sure = np.abs(slack) > 1e-9
        assert np.array_equal((slack <= 0)[sure], reached[sure])
        seen.append(slack)
    assert (np.concatenate(seen) <= 0).any() and (np.concatenate(seen) > 0).any()  # the draws cover both sides


def test_every_escape_and_way_out_counted_taken_was_left_along(checker, rng):
    """Seeded hands reaching into the swing, bounded prediction: every successful ``escape`` or ``way-out``
    re-plan is followed by the robot moving (the braking rule let it go); no contact while moving."""
    from test_timed import random_crossing

    from kgp.bench.dynamic import contact_classes

    planner = make_replanner("kg-b", model=StepToward())
    taken = 0
    for _ in range(4):
        motion = random_crossing(rng)
        result = simulate(checker, motion, START, GOAL, planner, BOUNDED, seed=3)
        assert contact_classes(result)["contacts_moving"] == 0
        for replan in result.replans:
            if replan.scope in ("escape", "way-out") and replan.success:
                taken += 1
                later = result.times > replan.time_s
                assert result.moving[later].any(), replan
    assert taken > 0  # the draws do take some


def test_a_robot_whose_start_the_arm_sits_on_had_no_way_out(checker):
    """The hand on the robot's wrist at the start from the first tick on, for good: every tick is a contact at
    rest, and the classification says the robot never moved and no way out existed."""
    from kgp.human import HumanMotion, arm_poses
    from kgp.robot import UR5E

    wrist = UR5E.joint_positions(START, WORKSPACE.base)[4]
    times = np.arange(0.0, 4.0, 1 / 30)
    motion = HumanMotion(times, arm_poses(ARM, np.repeat(wrist[None], len(times), axis=0), np.radians(25.0),
                                          np.array([0.0, -1.0, 0.0])))
    planner = make_replanner("kg-b", model=StepToward())
    result = simulate(checker, motion, START, GOAL, planner, BOUNDED, seed=3)
    assert result.contacts > 0 and not result.moving.any()
    kind = classify_hold(result, Separation(checker), motion, BOUNDED)
    assert kind["class"] == "never-moved" and kind["ticks_above_R"] == 0 and kind["gap_at_rest_m"] < 0
