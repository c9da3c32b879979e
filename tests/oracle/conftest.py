"""Factories for oracle tests: tiny runs of the real pipeline (OMPL, pybullet, HDF5)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from kgp.oracle.dataset import OracleSettings

#: Short budgets keep the suite quick; RRT* still solves most problems in 0.3 s.
FAST = OracleSettings(time_limit_s=0.3, robot="ur5e")


@pytest.fixture
def run_kgp():
    """Factory: run ``python -m kgp ARGS`` and return the CompletedProcess (text)."""

    def factory(*args: str, check: bool = True, timeout: float = 120) -> subprocess.CompletedProcess:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        proc = subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, timeout=timeout, env=env)
        if check and proc.returncode != 0:
            raise AssertionError(f"kgp {' '.join(args)} exited {proc.returncode}:\n{proc.stderr}")
        return proc

    return factory


@pytest.fixture
def shipped():
    from kgp.oracle.run import shipped_training_workspaces

    return shipped_training_workspaces()

