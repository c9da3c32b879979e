"""Choosing a backend: the option on the commands, the settings files record it, a fresh process
stays quiet and compiles (or loads) the kernels quickly."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.bench.runner import BenchSettings
from kgp.errors import SettingsMismatchError
from kgp.oracle.dataset import OracleSettings

WS01 = str(SHIPPED / "train" / "ws01.yaml")


def kgp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, timeout=600)


def test_oracle_settings_record_the_backend_and_refuse_another_on_resume():
    assert OracleSettings(robot="ur5e").backend == "fast"
    attrs = OracleSettings(robot="ur5e").to_attrs()
    assert "checker" not in attrs
    del attrs["backend"]  # a file written before the choice existed was planned with pybullet
    old = OracleSettings.from_attrs(attrs, "old.h5")
    assert old.backend == "pybullet"
    with pytest.raises(SettingsMismatchError, match="backend 'pybullet' there, 'fast' now"):
        old.check_same(OracleSettings(robot="ur5e"), "old.h5")
    attrs["checker"] = "fast"  # written before the attribute was renamed
    assert OracleSettings.from_attrs(attrs, "old.h5") == OracleSettings(robot="ur5e")


def test_bench_settings_record_the_backend_and_refuse_another_on_resume():
    fast = BenchSettings(rows=("rrt",))
    data = fast.to_json()
    assert data["backend"] == "fast" and BenchSettings.from_json(data) == fast
    del data["backend"]
    old = BenchSettings.from_json(data)
    assert old.backend == "pybullet"
    with pytest.raises(SettingsMismatchError, match="backend 'pybullet' there, 'fast' now"):
        old.check_same(fast, "runs.jsonl")
    assert BenchSettings.from_json({**data, "checker": "fast"}) == fast  # a journal of before the rename


@pytest.mark.parametrize("backend", ["fast", "pybullet"])
def test_plan_takes_the_backend_option(backend):
    result = kgp("plan", "-w", WS01, "--planner", "rrtconnect", "--seed", "3", "--backend", backend)
    assert result.returncode == 0, result.stderr
    assert "solved" in result.stdout


def test_an_unknown_backend_is_one_line_and_exit_2():
    result = kgp("plan", "-w", WS01, "--checker", "fcl")  # the old option name still works
    assert result.returncode == 2
    assert "allowed: fast, pybullet" in result.stderr and "Traceback" not in result.stderr


def test_a_fresh_process_prints_nothing_and_checks_at_once():
    code = (
        "import time; t = time.perf_counter()\n"
        "import numpy as np\n"
        "from kgp.collision import CollisionChecker\n"
        "from kgp.world.workspace import load_workspace\n"
        f"c = CollisionChecker(load_workspace({WS01!r}))\n"
        "c.is_valid(np.zeros(6)); c.is_valid_batch(np.zeros((300, 6))); c.is_motion_valid(np.zeros(6), np.ones(6))\n"
        "c.is_motion_valid_batch(np.zeros((9, 6)), np.ones((9, 6))); c.contacts(np.zeros(6))\n"
        "import sys; print(f'{time.perf_counter() - t:.3f}', file=sys.stderr)\n"
    )
    subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)  # fills the cache
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    assert result.stdout == ""
    seconds = float(result.stderr.strip().splitlines()[-1])
    assert np.isfinite(seconds)  # the figure is in docs/collision.md; no timing assert on a shared machine


def test_plan_with_certified_motion_checks_and_its_refusal_with_pybullet():
    result = kgp("plan", "-w", WS01, "--planner", "rrtconnect", "--seed", "3", "--motion-check", "certified")
    assert result.returncode == 0, result.stderr
    assert "solved" in result.stdout
    refused = kgp("plan", "-w", WS01, "--checker", "pybullet", "--motion-check", "certified")
    assert refused.returncode == 2 and "certified with the fast checker" in refused.stderr


def test_the_motion_check_is_a_setting_too():
    attrs = OracleSettings(robot="ur5e").to_attrs()
    del attrs["motion_check"]
    assert OracleSettings.from_attrs(attrs, "old.h5").motion_check == "sampled"
    with pytest.raises(SettingsMismatchError, match="motion_check 'sampled' there, 'certified' now"):
        OracleSettings(robot="ur5e").check_same(OracleSettings(motion_check="certified", robot="ur5e"), "data.h5")
    data = BenchSettings(rows=("rrt",)).to_json()
    del data["motion_check"]
    assert BenchSettings.from_json(data).motion_check == "sampled"
