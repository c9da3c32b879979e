"""Execution settings: the defaults each execution mode starts from."""

from __future__ import annotations

from kgp.simulate import SimulationConfig
from kgp.simulate.config import TIMED_LOOKAHEAD_S, TIMED_REPLAN_TIME_S, execution_defaults


def test_timed_execution_has_its_own_lookahead_and_replan_defaults():
    assert execution_defaults(True, None, None) == (TIMED_LOOKAHEAD_S, TIMED_REPLAN_TIME_S) == (1.0, 0.02)
    assert execution_defaults(False, None, None) == (SimulationConfig.lookahead_s, SimulationConfig.replan_time_s)
    assert execution_defaults(True, 0.3, None) == (0.3, TIMED_REPLAN_TIME_S)  # what the user gives is kept
    assert execution_defaults(False, None, 0.5) == (SimulationConfig.lookahead_s, 0.5)


def test_the_episode_time_is_read_under_its_old_name_too():
    config = SimulationConfig(episode_time_s=8.0, timed=True)
    assert SimulationConfig.from_dict(config.to_dict()) == config
    old = {("time_limit_s" if k == "episode_time_s" else k): v for k, v in config.to_dict().items()}
    assert SimulationConfig.from_dict(old) == config  # an episode JSON written before the rename
