"""A DAgger round (kgp.dagger, ``kgp aggregate``) with real pieces: a small real oracle file,
a tiny trained network, the real kg-b with repair, OMPL labels, HDF5 out, kill -9 and resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from kgp.cli import _run
from kgp.collision import CollisionChecker
from kgp.contract.ompl import plan_ompl
from kgp.contract.result import validate_path
from kgp.dagger import Rollout, Visit, aggregate, choose_states, read_rounds, roll_out
from kgp.errors import SettingsMismatchError
from kgp.model import ModelConfig, load_checkpoint, sha256_file
from kgp.oracle.dataset import OracleRecord, OracleSettings, build_dataset, read_dataset, write_dataset
from kgp.oracle.journal import journal_path, read_journal
from kgp.oracle.problems import sample_pair
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner
from kgp.robot.metrics import ee_path_length, joint_path_length
from kgp.train import LAST, TrainConfig, train
from kgp.world.workspace import load_workspace
from learning_data import REPO, small_workspace

TINY = ModelConfig(arch="residual", hidden=8, layers=2, step=0.2, robot="ur5e")


def make_hard_dataset(folder, per: int = 8, seed: int = 0):
    """``per`` non-trivial problems (the straight motion collides) in each of ws01 and the small
    workspace, planned by RRTConnect + simplification, written by the oracle's own writer."""
    rng = np.random.default_rng(seed)
    workspaces = {"ws01": load_workspace(REPO / "workspaces" / "train" / "ws01.yaml"), "small": small_workspace()}
    records = []
    for name, workspace in workspaces.items():
        with CollisionChecker(workspace) as checker:
            while sum(r.workspace == name for r in records) < per:
                start, goal = sample_pair(checker, rng)
                result = plan_ompl(checker, start, goal, "rrtconnect", 0.5)
                if not result.success:
                    continue
                index = sum(r.workspace == name for r in records)
                records.append(OracleRecord(
                    workspace=name, index=index, seed=int(rng.integers(1 << 62)), start=start, goal=goal,
                    split="test" if index % 4 == 3 else "train", status="solved", planning_time_s=0.01,
                    cost_ee_m=ee_path_length(result.waypoints, workspace.base, robot=checker.robot), cost_joint_rad=joint_path_length(result.waypoints),
                    waypoints=result.waypoints,
                ))
    out = folder / "oracle.h5"
    write_dataset(out, build_dataset(OracleSettings(seed=seed, planner="rrtconnect", robot="ur5e"), workspaces, records))
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """(dataset, model): 6 hard problems in each of ws01 and the small workspace, a network trained for one epoch."""
    folder = tmp_path_factory.mktemp("dagger")
    data = make_hard_dataset(folder, per=6, seed=5)
    train(data, folder / "run", TINY, TrainConfig(epochs=1, batch_size=4, device="cpu", threads=1))
    return data, folder / "run" / LAST


def _visit(step: int, branch: int, feasible: bool, accepted: bool) -> Visit:
    return Visit(np.full(6, step + 0.1 * branch), np.zeros(6), step, branch, feasible, accepted)


def test_choose_states_takes_failures_first_then_repairs_never_feasible_ones(rng):
    for trial in range(200):
        visits = tuple(_visit(s, b, *rng.choice([(True, True), (False, True), (False, False)], p=[0.5, 0.4, 0.1]))
                       for s in range(int(rng.integers(1, 12))) for b in (0, 1))
        count = int(rng.integers(1, 6))
        chosen = choose_states(Rollout("failed", 0, visits), count, np.random.default_rng(trial))
        assert chosen == choose_states(Rollout("failed", 0, visits), count, np.random.default_rng(trial))  # seeded
        failed = [v for v in visits if not v.accepted]
        repaired = [v for v in visits if not v.feasible and v.accepted]
        assert len(chosen) == min(count, len(failed) + len(repaired))
        assert all(not v.feasible for v in chosen)
        assert sum(not v.accepted for v in chosen) == min(count, len(failed))
        assert [(v.step, v.branch) for v in chosen] == sorted((v.step, v.branch) for v in chosen)


def test_roll_out_records_every_frontier_and_each_one_is_valid(files):
    data, model = files
    dataset = read_dataset(data)
    planner = make_planner("kg-b", model=resolve_model(model, "ur5e"), retreat=0.0)  # rolled out as DAgger does
    seen_repair = False
    for p in np.flatnonzero(dataset.split == "train")[:8]:
        with CollisionChecker(dataset.workspaces[str(dataset.workspace[p])]) as checker:
            start, goal = dataset.start[p], dataset.goal[p]
            rollout = roll_out(planner, checker, start, goal, time_limit=10.0)
            assert planner.observer is None  # the planner is left as it was
            if checker.is_motion_valid(start, goal):
                assert rollout.visits == () and rollout.status == "solved"
                continue
            steps = max(v.step for v in rollout.visits) + 1
            assert len(rollout.visits) == 2 * steps  # both branches, every step
            np.testing.assert_array_equal(rollout.visits[0].state, start)
            np.testing.assert_array_equal(rollout.visits[1].state, goal)
            np.testing.assert_array_equal(rollout.visits[0].target, goal)  # fixed targets: the other end
            np.testing.assert_array_equal(rollout.visits[1].target, start)
            assert all(checker.is_valid(v.state) for v in rollout.visits)
            seen_repair |= any(not v.feasible for v in rollout.visits)
            assert rollout.repair_rounds == len({v.step for v in rollout.visits if not v.feasible})
    assert seen_repair, "the tiny network never needed repair: the test exercises nothing"


def test_a_round_adds_train_split_labels_from_visited_states_and_kgp_train_reads_it(files, tmp_path):
    data, model = files
    out = tmp_path / "round1.h5"
    summary = aggregate(data, model, out, problems=6, states=2, label="rrtconnect", time_limit_s=0.5, seed=1)
    source, augmented = read_dataset(data), read_dataset(out)
    rounds, number = read_rounds(out, augmented)
    assert len(augmented) == len(source) + summary.labelled and summary.labelled > 0
    assert summary.rollouts == 6 and summary.labelled <= 2 * summary.rollouts
    old, new = number == 0, number == 1
    for key in ("workspace", "index", "start", "goal", "split", "status", "seed"):  # the originals, unchanged
        np.testing.assert_array_equal(getattr(augmented, key)[old], getattr(source, key))
    assert set(augmented.split[new]) == {"train"}
    train_ends = {tuple(q) for p in np.flatnonzero(source.split == "train") for q in (source.start[p], source.goal[p])}
    test_ends = {tuple(q) for p in np.flatnonzero(source.split == "test") for q in (source.start[p], source.goal[p])}
    for p in np.flatnonzero(new):
        assert tuple(augmented.goal[p]) in train_ends and tuple(augmented.goal[p]) not in test_ends
        if augmented.status[p] == "solved":  # only an exact path that the checker re-validates counts
            with CollisionChecker(augmented.workspaces[str(augmented.workspace[p])]) as checker:
                assert validate_path(checker, augmented.path(p), augmented.start[p], augmented.goal[p]) == ""
    assert int(augmented.solved[new].sum()) == summary.labels_solved
    (entry,) = rounds
    assert entry["round"] == 1 and entry["complete"] and entry["states"] == 2 and entry["label"] == "rrtconnect"
    assert entry["data_sha256"] == sha256_file(data) and entry["model_sha256"] == sha256_file(model)
    assert not journal_path(out).exists()
    again = aggregate(data, model, out, problems=6, states=2, label="rrtconnect", time_limit_s=0.5, seed=1)
    assert again.labelled_now == 0 and again.labelled == summary.labelled  # a finished round is not redone
    assert read_rounds(out)[0] == rounds

    # kgp train takes the augmented file as it is, and learns from the new solved motions too
    code = _run(["train", "--data", str(out), "--out", str(tmp_path / "tuned"), "--epochs", "1", "--threads", "1",
                 "--device", "cpu", "--init", str(model)])
    assert code == 0
    tuned = load_checkpoint(tmp_path / "tuned" / LAST, "ur5e")
    assert tuned["dataset"]["sha256"] == sha256_file(out)
    assert tuned["init"] == {"path": str(model), "sha256": sha256_file(model)}
    assert tuned["config"]["hidden"] == TINY.hidden  # the init's network, not the CLI's default width

    # a second round on the first one's output is round 2, and keeps round 1's record
    out2 = tmp_path / "round2.h5"
    second = aggregate(out, model, out2, problems=2, states=1, label="rrtconnect", time_limit_s=0.5, seed=1)
    rounds2, number2 = read_rounds(out2)
    assert [r["round"] for r in rounds2] == [1, 2] and second.round == 2
    augmented2 = read_dataset(out2)
    for p in np.flatnonzero(number2 == 2):  # rolled out from the oracle's own train problems, not round 1's labels
        assert tuple(augmented2.goal[p]) in train_ends
    assert rounds2[0] == entry and int((number2 == 2).sum()) == second.labelled
    np.testing.assert_array_equal(np.sort(number2[number2 < 2]), np.sort(number))


def test_bad_input_is_one_line_and_exit_2(files, tmp_path, capsys):
    data, model = files
    cases = [
        (["--planner", "rrtconnect"], "not a neural planner"),
        (["--label", "prm"], "--label must be one of"),
        (["--data", str(tmp_path / "missing.h5")], "no such file"),
        (["--model", str(data)], "not a readable kgp checkpoint"),
        (["--out", str(data)], "is the input dataset"),
    ]
    for extra, message in cases:
        args = ["aggregate", "--data", str(data), "--model", str(model), "--out", str(tmp_path / "o.h5"), *extra]
        assert _run(args) == 2, extra
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err, (extra, err)
    assert not (tmp_path / "o.h5").exists()
    out = tmp_path / "r.h5"
    aggregate(data, model, out, problems=1, states=1, time_limit_s=0.3)
    with pytest.raises(SettingsMismatchError, match="states 1 there, 2 now"):
        aggregate(data, model, out, problems=1, states=2, time_limit_s=0.3)


def test_kill_dash_nine_then_resume_gives_the_uninterrupted_round(files, tmp_path):
    data, model = files
    # RRT* uses its whole budget, so a label takes 0.3 s and the round is still labelling when killed
    common = ["--data", str(data), "--model", str(model), "--problems", "5", "--states", "2", "--label", "rrtstar",
              "--time", "0.3", "--jobs", "1", "--seed", "2"]
    out = tmp_path / "killed.h5"
    args = [sys.executable, "-m", "kgp", "aggregate", *common, "--out", str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    journal = journal_path(out)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            _, done = read_journal(journal) if journal.exists() else (None, [])
            if len(done) >= 2:
                break
            assert proc.poll() is None, "the round ended before it could be killed"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    _, before = read_journal(journal)
    assert len(before) >= 2
    assert _run(["aggregate", *common, "--out", str(out)]) == 0  # the same command resumes
    assert not journal.exists()
    whole = tmp_path / "whole.h5"
    assert _run(["aggregate", *common, "--out", str(whole)]) == 0
    resumed, uninterrupted = read_dataset(out), read_dataset(whole)
    for key in ("workspace", "index", "start", "goal", "split", "seed"):
        np.testing.assert_array_equal(getattr(resumed, key), getattr(uninterrupted, key))
    np.testing.assert_array_equal(read_rounds(out)[1], read_rounds(whole)[1])
    position = {(w, i): p for p, (w, i) in enumerate(zip(resumed.workspace.tolist(), resumed.index.tolist()))}
    for record in before:  # nothing labelled before the kill was lost or planned again
        p = position[record.key]
        assert resumed.status[p] == record.status and resumed.planning_time_s[p] == record.planning_time_s
        np.testing.assert_array_equal(resumed.path(p), record.waypoints)
    entry = json.loads(resumed.attrs["rounds"])[-1]
    assert entry["complete"] and entry["labelled"] == int((read_rounds(out)[1] == 1).sum())
