"""Planned ways out (kgp.simulate.waysout): the straight moves' profile that ranks them, and a way out taken."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.simulate.motion import Motion
from kgp.simulate.waysout import straight_positions
from kgp.trajectory import Limits


@pytest.mark.parametrize("scale", [1.0, 0.3])
def test_the_ranking_profile_follows_the_timed_straight_move(rng, scale):
    """Seeded straight moves: the analytic bang-coast-bang samples lie within 0.01 rad of the timed
    trajectory's at every time, end on the target and stay there."""
    limits = Limits.ur5e(scale)
    for _ in range(10):
        q = rng.uniform(-2, 2, 6)
        target = q + rng.uniform(-1.5, 1.5, 6) * (rng.random(6) < 0.7)
        motion = Motion.of_path(np.stack([q, target]), limits, 300.0)
        index = np.arange(1, len(motion) + 60)
        profile = straight_positions(q, target[None], limits.velocity_array, limits.acceleration_array, index / 300.0)[0]
        assert np.abs(profile - motion.positions[np.minimum(index, len(motion) - 1)]).max() <= 0.01
        assert np.allclose(profile[-1], target)


def test_a_hand_coming_at_the_holding_robot_is_escaped_by_a_planned_way_out():
    """A seeded hand reaching into the swing (the third of test_timed's draws): the robot takes a planned way
    out (a successful ``way-out`` re-plan) and reaches the goal without contact."""
    from scenario import WORKSPACE
    from test_timed import random_crossing, run

    from kgp.collision import CollisionChecker

    rng = np.random.default_rng(14)
    motion = [random_crossing(rng) for _ in range(3)][-1]
    with CollisionChecker(WORKSPACE) as checker:
        result = run(checker, motion, episode_time_s=4.0)
    assert any(r.scope == "way-out" and r.success for r in result.replans) and result.retreats
    assert result.status == "reached" and result.contacts == 0 and result.min_separation_m > 0
