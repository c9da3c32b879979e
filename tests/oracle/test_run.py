"""End to end: the oracle run is deterministic in its problems, resumable after kill -9, and refuses mixed settings."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from datetime import datetime, timedelta, timezone

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.errors import SettingsMismatchError
from kgp.oracle.dataset import OracleDataset, read_dataset
from kgp.oracle.journal import journal_path, read_journal
from kgp.oracle.problems import TEST
from kgp.oracle.run import resolve_workspaces, run_oracle

from .conftest import FAST


def assert_valid_dataset(data: OracleDataset) -> None:
    """Unique problems; every solved path starts/ends exactly at its problem and re-validates; others store none."""
    keys = list(zip(data.workspace.tolist(), data.index.tolist()))
    assert len(keys) == len(set(keys))
    checkers = {name: CollisionChecker(w, resolution=data.settings.resolution_rad) for name, w in data.workspaces.items()}
    try:
        for p in range(len(data)):
            path = data.path(p)
            if data.status[p] == "solved":
                assert np.array_equal(path[0], data.start[p]) and np.array_equal(path[-1], data.goal[p])
                assert checkers[data.workspace[p]].is_path_valid(path)
                assert np.isfinite(data.cost_ee_m[p])
            else:
                assert len(path) == 0 and np.isnan(data.cost_ee_m[p])
    finally:
        for checker in checkers.values():
            checker.close()


def test_problems_do_not_depend_on_the_number_of_processes(tmp_path):
    workspaces = resolve_workspaces(["2"])
    one = run_oracle(tmp_path / "one.h5", workspaces, 3, replace(FAST, time_limit_s=0.2), jobs=1)
    two = run_oracle(tmp_path / "two.h5", workspaces, 3, replace(FAST, time_limit_s=0.2), jobs=2)
    assert one.total == two.total == 6 and not journal_path(tmp_path / "one.h5").exists()
    a, b = read_dataset(tmp_path / "one.h5"), read_dataset(tmp_path / "two.h5")
    for key in ("workspace", "index", "seed", "split", "start", "goal"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert_valid_dataset(a)
    assert_valid_dataset(b)


def test_extending_keeps_done_problems_and_mismatch_is_refused(tmp_path):
    out = tmp_path / "o.h5"
    workspaces = resolve_workspaces(["1"])
    began = datetime.now(timezone.utc).replace(microsecond=0)
    run_oracle(out, workspaces, 2, FAST, jobs=1)
    before = read_dataset(out)
    # the first write of a run stamps the file; the final rewrite keeps that stamp
    assert datetime.fromisoformat(before.attrs["created_utc"]) - began < timedelta(seconds=1.5)
    time.sleep(1.1)  # a rewrite one second later must keep the creation time
    summary = run_oracle(out, resolve_workspaces(["2"]), 3, FAST, jobs=1)
    assert summary.planned == 4 and summary.total == 6
    after = read_dataset(out)
    assert np.array_equal(after.start[:2], before.start) and np.array_equal(after.path(0), before.path(0))
    assert list(after.workspaces) == ["ws01", "ws02"]
    assert after.attrs["created_utc"] == before.attrs["created_utc"]
    with pytest.raises(SettingsMismatchError, match="time_limit_s 0.3 there, 0.5 now"):
        run_oracle(out, workspaces, 3, replace(FAST, time_limit_s=0.5), jobs=1)
    with pytest.raises(SettingsMismatchError, match="same order"):
        run_oracle(out, resolve_workspaces(["2"])[1:], 3, FAST, jobs=1)


def test_kill_dash_nine_then_resume(tmp_path, run_kgp):
    out = tmp_path / "oracle.h5"
    args = ["oracle", "--workspaces", "1", "--per", "10", "--time", "0.4", "--jobs", "2", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "kgp", *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    journal = journal_path(out)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            _, done = read_journal(journal) if journal.exists() else (None, [])
            if len(done) >= 3:
                break
            assert proc.poll() is None, "the oracle ended before it could be killed"
            time.sleep(0.1)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        try:  # the orphaned pool workers: ours, started with the session above
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    _, before = read_journal(journal)
    assert len(before) >= 3
    read_dataset(out)  # the file opens after kill -9
    run_kgp(*args)
    data = read_dataset(out)
    assert len(data) == 10 and not journal.exists()
    assert_valid_dataset(data)
    position = {(w, i): p for p, (w, i) in enumerate(zip(data.workspace.tolist(), data.index.tolist()))}
    for record in before:  # nothing finished before the kill was lost or redone
        p = position[record.key]
        assert data.status[p] == record.status and data.planning_time_s[p] == record.planning_time_s
        assert np.array_equal(data.path(p), record.waypoints if record.status == "solved" else np.zeros((0, 6)))
    info = run_kgp("oracle", "info", str(out)).stdout
    assert "ws01" in info and "status:" in info and "planning time" in info
    solved = int(data.solved.sum())
    assert f"{solved / 10:.1%}" in info
    assert int((data.split == TEST).sum()) == 1


def test_cli_refuses_other_settings_with_one_line(tmp_path, run_kgp):
    out = tmp_path / "o.h5"
    run_kgp("oracle", "--workspaces", "1", "--per", "1", "--time", "0.2", "--jobs", "1", "--out", str(out))
    proc = run_kgp("oracle", "--workspaces", "1", "--per", "1", "--time", "0.2", "--seed", "1", "--jobs", "1", "--out", str(out), check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()]
    assert "seed 0 there, 1 now" in proc.stderr
    bad = run_kgp("oracle", "info", str(tmp_path / "missing.h5"), check=False)
    assert bad.returncode == 2 and "no such file" in bad.stderr


@pytest.mark.ray
def test_ray_backend_streams_the_same_problems(tmp_path):
    ray = pytest.importorskip("ray")
    workspaces = resolve_workspaces(["1"])
    other = replace(FAST, seed=FAST.seed + 1)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        summary = run_oracle(tmp_path / "ray.h5", workspaces, 4, FAST, ray_address="auto")
        # Ray's worker processes outlive a run: the second one must set them up with its own settings
        run_oracle(tmp_path / "ray-other.h5", workspaces, 4, other, ray_address="auto")
    finally:
        ray.shutdown()
    local = run_oracle(tmp_path / "local.h5", workspaces, 4, FAST, jobs=1)
    assert summary.total == local.total == 4 and summary.workers == 2
    a, b = read_dataset(tmp_path / "ray.h5"), read_dataset(tmp_path / "local.h5")
    assert np.array_equal(a.start, b.start) and np.array_equal(a.goal, b.goal) and np.array_equal(a.split, b.split)
    assert_valid_dataset(a)
    run_oracle(tmp_path / "local-other.h5", workspaces, 4, other, jobs=1)
    c, d = read_dataset(tmp_path / "ray-other.h5"), read_dataset(tmp_path / "local-other.h5")
    assert np.array_equal(c.start, d.start) and np.array_equal(c.goal, d.goal) and not np.array_equal(c.start, a.start)


def test_workspace_selection_past_twelve_and_from_files(shipped):
    from kgp.errors import InputError
    from kgp.oracle.run import SHIPPED_TRAIN, training_workspaces

    chosen = training_workspaces(14)
    assert [w.name for w in chosen[:12]] == [w.name for w in shipped] and [w.name for w in chosen[12:]] == ["gen13", "gen14"]
    assert chosen[12] == training_workspaces(13)[12]  # seeded: the same layout every time
    files = resolve_workspaces([str(SHIPPED_TRAIN / "ws03.yaml"), "1"])
    assert [w.name for w in files] == ["ws03", "ws01"]
    with pytest.raises(InputError, match="given twice"):
        resolve_workspaces(["2", str(SHIPPED_TRAIN / "ws01.yaml")])


def test_ctrl_c_saves_what_finished_and_says_how_to_resume(tmp_path):
    out = tmp_path / "o.h5"
    args = [sys.executable, "-m", "kgp", "oracle", "--workspaces", "1", "--per", "40", "--time", "0.3", "--jobs", "2", "--out", str(out)]
    # a shell may have started us with SIGINT ignored; the child must see the user's Ctrl-C
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and len(read_journal(journal_path(out))[1] if journal_path(out).exists() else []) < 2:
            time.sleep(0.1)
        os.killpg(proc.pid, signal.SIGINT)  # the terminal sends Ctrl-C to the whole group
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130
    assert "rerun the same command to resume" in err and "Traceback" not in err and "leaked" not in err
    assert not journal_path(out).exists()
    assert 2 <= len(read_dataset(out)) < 40
