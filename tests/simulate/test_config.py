"""Execution settings: the defaults each execution mode starts from."""

from __future__ import annotations

from kgp.simulate import SimulationConfig
from kgp.simulate.config import TIMED_LOOKAHEAD_S, TIMED_REPLAN_TIME_S, execution_defaults


def test_timed_execution_has_its_own_lookahead_and_replan_defaults():
    assert execution_defaults(True, None, None) == (TIMED_LOOKAHEAD_S, TIMED_REPLAN_TIME_S) == (1.0, 0.02)
    assert execution_defaults(False, None, None) == (SimulationConfig.lookahead_s, SimulationConfig.replan_time_s)
    assert execution_defaults(True, 0.3, None) == (0.3, TIMED_REPLAN_TIME_S)  # what the user gives is kept
    assert execution_defaults(False, None, 0.5) == (SimulationConfig.lookahead_s, 0.5)
