"""OMPL's own console lines never reach the user: kgp reports every outcome as a status and a reason."""

from __future__ import annotations

import os
import subprocess
import sys

SCRIPT = """
from kgp.contract.ompl import import_ompl
ob, og = import_ompl()
space = ob.RealVectorStateSpace(2)
bounds = ob.RealVectorBounds(2)
bounds.setLow(0.0)
bounds.setHigh(1.0)
space.setBounds(bounds)
setup = og.SimpleSetup(space)
setup.setStateValidityChecker(lambda state: False)  # nothing is valid: OMPL logs an error when it solves
start, goal = space.allocState(), space.allocState()
start[0] = start[1] = 0.1
goal[0] = goal[1] = 0.9
setup.setStartAndGoalStates(start, goal)
setup.solve(0.05)
import os
os._exit(0)  # no nanobind leak report at exit: only OMPL's lines are under test
"""


def _stderr(debug: str | None) -> str:
    env = {k: v for k, v in os.environ.items() if k != "KGP_DEBUG"}
    if debug is not None:
        env["KGP_DEBUG"] = debug
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stderr + done.stdout


def test_ompl_errors_are_silent_by_default_and_shown_with_kgp_debug():
    assert "Error" not in _stderr(None) and "Warning" not in _stderr(None)
    shown = _stderr("1")
    assert "Error" in shown or "Warning" in shown  # the same solve, with OMPL's log on
