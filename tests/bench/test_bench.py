"""The benchmark: the margin protocol, the benchmark's own validation, and every output, end to end.

The dataset comes from tests/learning_data.py (real checker-validated paths,
no OMPL run); the model is a stand-in (``standin.StepToward``) or an untrained
tiny checkpoint, so kg-b often fails and the oracle's cost becomes the reference.
"""

from __future__ import annotations

import json
import math
import sqlite3

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.bench.ompldb import write_ompl_db
from kgp.bench.problems import dataset_problems, fresh_problems
from kgp.bench.protocol import OVER_MARGIN, Row, make_rows, run_row
from kgp.bench.report import read_runs_csv, summarize, write_report
from kgp.bench.runner import BenchSettings, run_bench
from kgp.collision import CollisionChecker
from kgp.contract.result import settle
from kgp.errors import InputError, SettingsMismatchError
from kgp.files.formats import BENCH_RUN_COLUMNS
from kgp.world.workspace import load_workspace
from learning_data import make_dataset
from standin import StepToward

OMPL_TABLES = {"experiments", "plannerConfigs", "runs", "progress", "enums"}


@pytest.fixture(scope="session")
def dataset(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("bench-data"), per=10, names=("ws01", "small"), test_every=5)


@pytest.fixture(scope="module")
def scene():
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws02.yaml"))
    problems = fresh_problems([checker.workspace], per=2, seed=3)
    yield checker, problems.problems
    checker.close()


def test_rows_follow_the_papers_protocol():
    rows = make_rows(["kg-b"], ["rrt", "rrtstar", "bfmt"], [0.1, 0.3])
    assert [r.label for r in rows] == ["kg-b", "rrt", "rrtstar@10%", "rrtstar@30%", "bfmt@10%", "bfmt@30%"]
    assert all(Row.parse(r.label) == r for r in rows)
    with pytest.raises(InputError, match="--against"):
        make_rows(["rrt"], [], [0.1])
    with pytest.raises(InputError, match="unknown planner"):
        make_rows(["kg-b"], ["prm9"], [0.1])


def test_the_validator_rejects_a_path_in_collision(scene):
    """Fresh problems are non-trivial: the straight motion between their ends collides."""
    checker, problems = scene
    for problem in problems:
        start, goal = problem.start, problem.goal
        claim = dict(planning_time_s=0.0, collision_checks=0)
        result = settle("kg-b", checker, start, goal, np.stack([start, goal]), **claim)
        assert result.status == "invalid" and len(result.waypoints) == 0 and math.isnan(result.ee_path_length_m)
        assert "collides" in result.reason and result.validation_checks > 0
        assert settle("kg-b", checker, start, goal, np.stack([start + 1e-9, goal]), **claim).status == "invalid"  # exact ends


@pytest.mark.parametrize("planner", ["rrtstar", "bfmt"])
def test_margin_rows_stop_at_the_target_and_fail_above_it(scene, planner):
    checker, problems = scene
    problem = problems[0]
    easy = run_row(Row(planner, 0.1), checker, problem.start, problem.goal, max_time=3.0, reference_cost=100.0)
    assert easy.success and easy.result.ee_path_length_m <= easy.target_cost_m == pytest.approx(110.0)
    assert easy.result.planning_time_s < 2.5 and easy.attempts == 1  # stopped at the first path, not at max_time
    hard = run_row(Row(planner, 0.1), checker, problem.start, problem.goal, max_time=1.0, reference_cost=1e-3)
    assert not hard.success and hard.status in (OVER_MARGIN, "timeout", "approximate")  # it used its time
    assert 0.9 <= hard.result.planning_time_s < 2.0 and hard.result.collision_checks > 0  # it used its time, no more


def test_fresh_problems_are_seeded(scene):
    checker, problems = scene
    again = fresh_problems([checker.workspace], per=2, seed=3).problems
    assert all(np.array_equal(a.start, b.start) and np.array_equal(a.goal, b.goal) for a, b in zip(problems, again))
    assert all(checker.is_valid(p.start) and checker.is_valid(p.goal) for p in problems)


def test_fresh_problems_with_trivial_pairs_are_the_uniform_reachable_pairs(scene):
    """--allow-trivial keeps pairs joined straight (the paper's protocol as described); without it none are."""
    checker, _ = scene
    hard = fresh_problems([checker.workspace], per=12, seed=4)
    mixed = fresh_problems([checker.workspace], per=12, seed=4, allow_trivial=True)
    assert hard.source == "fresh" and mixed.source == "fresh+trivial"
    assert not any(checker.is_motion_valid(p.start, p.goal) for p in hard.problems)
    trivial = sum(checker.is_motion_valid(p.start, p.goal) for p in mixed.problems)
    assert 0 < trivial < 12  # ws02: most uniform pairs are trivial, not all
    assert all(checker.is_valid(p.start) and checker.is_valid(p.goal) for p in mixed.problems)


def test_cli_allow_trivial(dataset, tmp_path, capsys):
    """kgp bench -w ... --allow-trivial plans trivial pairs too (source fresh+trivial); with --data it is refused."""
    from kgp.cli import _run

    out = tmp_path / "trivial"
    argv = ["bench", "-w", str(SHIPPED / "train" / "ws02.yaml"), "--per", "4", "--allow-trivial", "--planners", "kg-b-paper",
            "--against", "rrtconnect", "--margins", "0.1", "--max-time", "0.3", "--model", "kg-static", "--out", str(out),
            "--jobs", "1"]
    assert _run(argv) == 0
    assert "4 problems from fresh+trivial" in (out / "summary.md").read_text()
    assert len(read_runs_csv(out / "runs.csv")) == 4 * 2
    capsys.readouterr()
    assert _run(["bench", "--data", str(dataset), "--allow-trivial", "--out", str(tmp_path / "refused")]) == 2
    assert "--allow-trivial applies to fresh problems" in capsys.readouterr().err


def test_run_report_and_resume_in_process(dataset, tmp_path):
    problems = dataset_problems(dataset, limit=3)
    assert [p.workspace for p in problems.problems] == ["ws01", "small", "ws01"]  # interleaved
    rows = make_rows(["kg-b", "kg-hybrid"], ["rrt", "rrtstar"], [0.3])
    settings = BenchSettings(rows=tuple(r.label for r in rows), max_time_s=0.5, source=problems.source, model="step")
    run = run_bench(tmp_path, problems, settings, StepToward(), jobs=1)
    assert run.planned == 3 and len(run.records) == 3 * len(rows)
    for record in run.records:
        assert set(record) == set(BENCH_RUN_COLUMNS)
        if record["planner"] == "rrtstar@30%":
            assert record["reference_source"] in ("kg-b", "oracle") and record["reference_cost_m"] > 0
    meta = {"source": problems.source, "max_time_s": 0.5, "seed": 0}
    summary = write_report(tmp_path, run.records, list(settings.rows), meta)
    write_ompl_db(tmp_path, run.records, list(settings.rows), meta)
    again = run_bench(tmp_path, problems, settings, StepToward(), jobs=1)
    assert again.planned == 0 and again.records == run.records
    recomputed = summarize(read_runs_csv(tmp_path / "runs.csv"), settings.rows)
    assert recomputed["planners"] == json.loads((tmp_path / "summary.json").read_text())["planners"] == summary["planners"]
    with pytest.raises(SettingsMismatchError, match="max_time_s"):
        run_bench(tmp_path, problems, BenchSettings(rows=settings.rows, max_time_s=1.0, source=problems.source, model="step"),
                  StepToward(), jobs=1)


def test_cli_writes_every_output(dataset, tmp_path):
    from kgp.cli import _run
    from kgp.model import KGNet, ModelConfig, save_checkpoint

    model = tmp_path / "tiny.pt"
    save_checkpoint(model, KGNet(ModelConfig(hidden=8, layers=1, robot="ur5e")))
    out = tmp_path / "bench"
    argv = ["bench", "--data", str(dataset), "--model", str(model), "--limit", "4", "--planners", "kg-b", "kg-hybrid",
            "--against", "rrt", "rrtstar", "bfmt", "--margins", "0.1", "0.3", "--max-time", "0.4", "--out", str(out), "--jobs", "2"]
    assert _run(argv) == 0
    for name in ("runs.csv", "summary.md", "summary.json", "workspaces.csv", "cost.png", "time.png",
                 "success_by_workspace.png", "ompl-logs/ws01.log", "ompl-logs/small.log", "ompl.db"):
        assert (out / name).stat().st_size > 0, name
    records = read_runs_csv(out / "runs.csv")
    labels = ["kg-b", "kg-hybrid", "rrt", "rrtstar@10%", "rrtstar@30%", "bfmt@10%", "bfmt@30%"]
    assert len(records) == 4 * len(labels) and {r["planner"] for r in records} == set(labels)
    assert {(r["workspace"], r["problem"]) for r in records} == {("ws01", 4), ("ws01", 9), ("small", 4), ("small", 9)}
    summary = json.loads((out / "summary.json").read_text())
    for label in labels:
        mine = [r for r in records if r["planner"] == label]
        assert summary["planners"][label]["successes"] == sum(r["success"] for r in mine)
        times = [r["planning_time_s"] for r in mine]
        assert summary["planners"][label]["time_s"]["mean"] == pytest.approx(np.mean(times))
    assert "| kg-b |" in (out / "summary.md").read_text()
    with sqlite3.connect(out / "ompl.db") as db:
        tables = {name for (name,) in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        assert OMPL_TABLES <= tables
        assert db.execute("SELECT count(*) FROM runs").fetchone()[0] == len(records)
        assert {n for (n,) in db.execute("SELECT name FROM experiments")} == {"ws01", "small"}
        assert {n for (n,) in db.execute("SELECT name FROM plannerConfigs")} == set(labels)
        columns = {row[1] for row in db.execute("PRAGMA table_info(runs)")}
        assert {"time", "solved", "status", "ee_path_length", "collision_checks"} <= columns
        solved = db.execute("SELECT sum(solved) FROM runs").fetchone()[0]
        assert solved == sum(r["success"] for r in records)


@pytest.mark.ray
def test_ray_backend_runs_the_same_problems_and_rows(dataset, tmp_path):
    ray = pytest.importorskip("ray")
    from kgp.model import KGNet, ModelConfig, save_checkpoint

    model = tmp_path / "tiny.pt"
    save_checkpoint(model, KGNet(ModelConfig(hidden=8, layers=1, robot="ur5e")))
    problems = dataset_problems(dataset, limit=3)
    settings = BenchSettings(rows=("kg-b", "kg-hybrid", "rrt"), max_time_s=0.5, source=problems.source, model=str(model))
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = run_bench(tmp_path / "ray", problems, settings, str(model), ray_address="auto")
    finally:
        ray.shutdown()
    local = run_bench(tmp_path / "local", problems, settings, str(model), jobs=1)
    assert remote.workers == 2 and remote.planned == local.planned == 3
    key = [(r["workspace"], r["problem"], r["planner"]) for r in remote.records]
    assert key == [(r["workspace"], r["problem"], r["planner"]) for r in local.records]
    for a, b in zip(remote.records, local.records):
        if a["planner"].startswith("kg"):  # deterministic given the model and the problem
            assert a["success"] == b["success"] and a["ee_path_length_m"] == pytest.approx(b["ee_path_length_m"], nan_ok=True)
