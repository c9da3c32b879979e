"""One worker payload shape (issue #24, item 4): the oracle, the benchmark and DAgger hand their workers a
kgp.parallel.payload.WorkerPayload, which survives the trip to a spawned process and builds each worker's
checkers alike."""

from __future__ import annotations

import pickle

from kgp.bench.runner import BenchSettings
from kgp.bench.runner import run_payload as bench_payload
from kgp.oracle.dataset import OracleSettings
from kgp.oracle.tasks import run_payload as oracle_payload
from kgp.parallel.payload import Checking, WorkerPayload
from kgp.world.workspace import Box


def test_the_oracle_and_the_benchmark_build_the_same_shape(make_workspace):
    workspaces = {"a": make_workspace(name="a"), "b": make_workspace(Box("b", (0.5, 0.0, 0.3), (0.1, 0.1, 0.1)), name="b")}
    oracle = oracle_payload(workspaces, OracleSettings(robot="ur5e", motion_check="certified"), None)
    assert type(oracle) is WorkerPayload and list(oracle.workspaces) == ["a", "b"]  # run order kept
    assert oracle.checking == Checking(0.01, "fast", "certified") and oracle.robot == "ur5e"
    bench = bench_payload(workspaces, BenchSettings(rows=("rrtconnect",), max_time_s=1.0, seed=0), "kg-static.pt")
    assert type(bench) is WorkerPayload and bench.model == "kg-static.pt"


def test_a_payload_survives_pickling_and_builds_each_workspaces_checker_once(make_workspace):
    payload = WorkerPayload({"a": make_workspace(name="a")}, None, Checking(0.05, "fast", "sampled"))
    again = pickle.loads(pickle.dumps(payload))
    assert again.workspaces == payload.workspaces and again.checking == payload.checking
    checker = again.checker("a")
    assert checker is again.checker("a") and checker.resolution == 0.05 and checker.motion_check == "sampled"
    assert again.checker("a", motion_check="certified").motion_check == "certified"
