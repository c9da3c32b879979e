"""The oracle with the worker's arm (``--human``): poses at seeded times, paths valid around
them, the same problems for any process count, resuming held to the same motion, static runs
untouched, and ``kgp train`` learning human nodes from such a file.

Tiny runs: one workspace (ws01, which has no ``human:`` section, so the default arm is used),
a 5 s synthesised motion, 6 problems at 0.3 s each.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import replace

import h5py
import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.errors import SettingsMismatchError
from kgp.files.formats import ORACLE_HUMAN, ORACLE_HUMAN_TIME, ORACLE_MOTION, ORACLE_PROBLEM_KEYS
from kgp.human import default_arm, read_motion_csv, synthesize_motion, write_motion_csv
from kgp.oracle.dataset import OracleRecord, read_dataset
from kgp.oracle.human import OracleMotion, human_time
from kgp.oracle.journal import Journal, journal_path
from kgp.oracle.run import resolve_workspaces, run_oracle

from .conftest import FAST

PER = 6


@pytest.fixture(scope="module")
def human_run(tmp_path_factory):
    """(folder, motion CSV, its motion, the dataset written by a -j1 run with it)."""
    folder = tmp_path_factory.mktemp("human")
    workspace = resolve_workspaces(["1"])[0]
    motion = synthesize_motion(workspace, default_arm(workspace), seed=0, duration=5.0)
    csv = folder / "motion.csv"
    write_motion_csv(motion, csv)
    run_oracle(folder / "one.h5", [workspace], PER, FAST, jobs=1, motion=OracleMotion(read_motion_csv(csv), str(csv)))
    return folder, csv, motion, read_dataset(folder / "one.h5")


def test_each_problem_stores_the_arm_at_its_seeded_time(human_run):
    _, csv, motion, data = human_run
    assert data.human.shape == (PER, 4, 3) and data.human_time_s.shape == (PER,)
    for p in range(PER):
        assert data.human_time_s[p] == human_time(int(data.seed[p]), motion)
        np.testing.assert_array_equal(data.human[p], motion.at(data.human_time_s[p]))
    assert np.all((data.human_time_s >= motion.start) & (data.human_time_s <= motion.end))
    assert len(np.unique(data.human_time_s)) == PER
    # the file holds the motion and the arm: it is self-contained
    np.testing.assert_array_equal(data.motion.motion.times, motion.times)
    np.testing.assert_array_equal(data.motion.motion.joints, motion.joints)
    assert data.motion.source == str(csv) and data.motion.sha256 == OracleMotion(motion).sha256
    arm = data.workspaces["ws01"].human
    assert arm is not None and arm == default_arm(resolve_workspaces(["1"])[0])


def test_every_solved_path_is_valid_around_its_arm(human_run):
    data = human_run[3]
    assert data.solved.any()
    with CollisionChecker(data.workspaces["ws01"], resolution=data.settings.resolution_rad) as static:
        for p in range(PER):
            checker = static.with_human(data.human[p])
            assert checker.is_valid(data.start[p]) and checker.is_valid(data.goal[p])
            assert not checker.is_motion_valid(data.start[p], data.goal[p]), "trivial pairs are rejected with the arm in place"
            if data.solved[p]:
                path = data.path(p)
                assert np.array_equal(path[0], data.start[p]) and np.array_equal(path[-1], data.goal[p])
                assert checker.is_path_valid(path)
            else:
                assert len(data.path(p)) == 0


def test_same_problems_and_times_with_two_processes_and_info_shows_the_human(human_run, run_kgp):
    folder, csv, _, one = human_run
    out = folder / "two.h5"
    run_kgp("oracle", "--workspace", "1", "--human", str(csv), "--per", str(PER), "--time", "0.3", "--jobs", "2", "--out", str(out))
    two = read_dataset(out)
    for key in ("workspace", "index", "seed", "split", "start", "goal", "human", "human_time_s"):
        assert np.array_equal(getattr(one, key), getattr(two, key)), key
    assert two.motion.sha256 == one.motion.sha256
    info = run_kgp("oracle", "info", str(out)).stdout
    assert "human: arm poses for 6 problems from" in info and "motion.csv" in info


def test_resuming_refuses_another_motion_or_none(human_run, tmp_path):
    folder, _, motion, _ = human_run
    workspaces = resolve_workspaces(["1"])
    other = OracleMotion(synthesize_motion(workspaces[0], default_arm(workspaces[0]), seed=1, duration=5.0), "other.csv")
    with pytest.raises(SettingsMismatchError, match="another motion"):
        run_oracle(folder / "one.h5", workspaces, PER, FAST, jobs=1, motion=other)
    with pytest.raises(SettingsMismatchError, match="resume it with --motion"):
        run_oracle(folder / "one.h5", workspaces, PER, FAST, jobs=1)
    # the same motion resumes: nothing left to plan
    assert run_oracle(folder / "one.h5", workspaces, PER, FAST, jobs=1, motion=OracleMotion(motion, "renamed.csv")).planned == 0
    # extending a copy keeps the poses it holds and draws the new problem's at its own time
    grown = tmp_path / "grown.h5"
    shutil.copy(folder / "one.h5", grown)
    assert run_oracle(grown, workspaces, PER + 1, FAST, jobs=1, motion=OracleMotion(motion, "m.csv")).planned == 1
    before, after = read_dataset(folder / "one.h5"), read_dataset(grown)
    np.testing.assert_array_equal(after.human[:PER], before.human)
    np.testing.assert_array_equal(after.human[PER], motion.at(human_time(int(after.seed[PER]), motion)))
    # journal lines carry the pose, bit for bit
    record = after.records()[PER]
    back = OracleRecord.from_json(json.loads(json.dumps(record.to_json())))
    assert np.array_equal(back.human, record.human) and back.human_time_s == record.human_time_s
    # a journal (no file yet) is held to its motion too
    out = tmp_path / "j.h5"
    Journal(journal_path(out), FAST, {"sha256": other.sha256, "source": other.source}).close()
    with pytest.raises(SettingsMismatchError, match="another motion"):
        run_oracle(out, workspaces, 1, FAST, jobs=1, motion=OracleMotion(motion, "m.csv"))


def test_a_static_run_is_unchanged(human_run, tmp_path):
    folder = human_run[0]
    out = tmp_path / "static.h5"
    run_oracle(out, resolve_workspaces(["1"]), 2, replace(FAST, time_limit_s=0.2), jobs=1)
    with h5py.File(out, "r") as f:
        assert set(f) == {"workspaces", "problems", "paths"}
        assert set(f["problems"]) == set(ORACLE_PROBLEM_KEYS)
        assert "human:" not in f["workspaces/ws01"].attrs["yaml"]
    data = read_dataset(out)
    assert data.human is None and data.human_time_s is None and data.motion is None
    assert set(data.records()[0].to_json()) == {
        "workspace", "index", "seed", "start", "goal", "split", "status", "planning_time_s", "cost_ee_m", "cost_joint_rad", "waypoints",
    }
    with pytest.raises(SettingsMismatchError, match="without a human"):
        run_oracle(out, resolve_workspaces(["1"]), 2, replace(FAST, time_limit_s=0.2), jobs=1,
                   motion=read_dataset(folder / "one.h5").motion)
    with h5py.File(folder / "one.h5", "r") as f:
        assert {ORACLE_HUMAN, ORACLE_HUMAN_TIME} <= set(f["problems"]) and ORACLE_MOTION in f


def test_kgp_train_learns_human_nodes_from_such_a_file(human_run, tmp_path):
    import torch

    from kgp.cli import _run
    from kgp.model import load_model
    from kgp.train import LAST

    folder, _, _, data = human_run
    out = tmp_path / "run"
    assert _run(["train", "--data", str(folder / "one.h5"), "--out", str(out), "--epochs", "1", "--batch-size", "2",
                 "--hidden", "8", "--layers", "2", "--step", "0.3", "--device", "cpu", "--threads", "1",
                 "--clearance", "100"]) == 0  # the penalty then includes the arm's capsules
    assert torch.load(out / LAST, weights_only=True)["config"]["human_nodes"] == 4
    model = load_model(out / LAST, "ur5e")
    corners = data.workspaces["ws01"].corners()
    step = model.predict(data.start[:2], data.goal[:2], corners, human=data.human[0])
    assert step.shape == (2, 6) and np.all(np.isfinite(step))
