"""Batch planning: the Python API (kgp.planner.batch) and ``kgp plan --queries FILE.csv`` (results, resume, refusals)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.cli import _run
from kgp.collision import CollisionChecker
from kgp.contract.result import validate_path
from kgp.errors import InputError
from kgp.files.formats import QUERY_COLUMNS
from kgp.planner.batch import BatchSettings, plan_many
from kgp.planner.queries import random_query
from kgp.planner.queryfile import journal_path, read_plans, read_queries
from kgp.world.workspace import load_workspace

WS05 = SHIPPED / "train" / "ws05.yaml"


@pytest.fixture(scope="module")
def queries():
    checker = CollisionChecker(load_workspace(WS05))
    rng = np.random.default_rng(41)
    pairs = [random_query(checker, rng) for _ in range(6)]
    yield checker, np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])
    checker.close()


def _csv(path, starts, goals):
    rows = [",".join(f"{v:.17g}" for v in np.concatenate([a, b])) for a, b in zip(starts, goals)]
    path.write_text("# seeded queries\n" + ",".join(QUERY_COLUMNS) + "\n" + "\n".join(rows) + "\n")
    return path


def test_plan_many_returns_settled_paths_in_order_each_with_its_seed(queries):
    checker, starts, goals = queries
    settings = BatchSettings(planner="kg-b-fast", model="kg-static", time_limit=2.0, seed=5)
    results = plan_many(checker.workspace, starts, goals, settings, jobs=1)
    assert len(results) == len(starts) and sum(r.success for r in results) >= 4
    for a, b, result in zip(starts, goals, results):
        if result.success:
            assert validate_path(checker, result.waypoints, a, b) == ""
    # query i is planned with seed 5 + i, whichever worker and batch it is in
    alone = plan_many(checker.workspace, starts[3:4], goals[3:4], BatchSettings(
        planner="kg-b-fast", model="kg-static", time_limit=2.0, seed=8), jobs=1)
    np.testing.assert_array_equal(alone[0].waypoints, results[3].waypoints)


def test_bad_queries_are_refused_in_one_line(tmp_path, queries):
    checker, starts, goals = queries
    with pytest.raises(InputError, match=r"\(N, 6\)"):
        plan_many(checker.workspace, starts[:, :5], goals[:, :5], jobs=1)
    with pytest.raises(InputError, match="unknown planner"):
        BatchSettings(planner="kg-z")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="header must be start_q1"):
        read_queries(bad)
    bad.write_text(",".join(QUERY_COLUMNS) + "\n" + ",".join(["0"] * 11) + "\n")
    with pytest.raises(InputError, match="line 2: 12 numbers"):
        read_queries(bad)


def test_cli_plans_a_csv_into_one_results_file_and_resumes(tmp_path, queries, capsys):
    checker, starts, goals = queries
    csv = _csv(tmp_path / "queries.csv", starts, goals)
    out = tmp_path / "plans.jsonl"
    command = ["plan", "--queries", str(csv), "-w", str(WS05), "--out", str(out), "--planner", "kg-b-fast", "--model",
               "kg-static", "--time", "2", "-j", "1"]
    assert _run(command) == 0
    header, lines = read_plans(out)
    assert header["format"] == "kgp-plans/1" and header["count"] == len(starts)
    assert [line["row"] for line in lines] == list(range(len(starts))) and not journal_path(out).exists()
    for line, a, b in zip(lines, starts, goals):
        assert line["start"] == a.tolist() and line["goal"] == b.tolist()
        if line["success"]:
            assert validate_path(checker, np.array(line["waypoints"]), a, b) == ""
    # a run stopped after three queries: its journal; the same command plans only the rest
    first = out.read_text().splitlines()
    kept = json.loads(first[1])
    kept["planning_time_s"] = 123.0  # a mark: a re-planned row would lose it
    journal_path(out).write_text("\n".join([first[0], json.dumps(kept), first[2], first[3]]) + "\n")
    out.unlink()
    assert _run(command) == 0
    again = out.read_text().splitlines()
    assert json.loads(again[1])["planning_time_s"] == 123.0
    assert [json.loads(x)["waypoints"] for x in again[2:]] == [json.loads(x)["waypoints"] for x in first[2:]]
    # an existing output is kept unless --force; another run's journal is refused
    assert _run(command) != 0
    foreign = first[0].replace('"seed": 0', '"seed": 9') + "\n"
    journal_path(out).write_text(foreign)
    assert _run(command + ["--force"]) == 0  # --force: the output overwritten, the other run's journal dropped
    assert len(read_plans(out)[1]) == len(starts) and not journal_path(out).exists()
    journal_path(out).write_text(foreign)
    out.unlink()
    assert _run(command) == 2
    assert "holds another run" in capsys.readouterr().err


def test_cli_records_planner_options_in_the_header(tmp_path, queries):
    _, starts, goals = queries
    csv = _csv(tmp_path / "queries.csv", starts[:2], goals[:2])
    out = tmp_path / "plans.jsonl"
    command = ["plan", "--queries", str(csv), "-w", str(WS05), "--out", str(out), "--model", "kg-static", "--time", "1",
               "-j", "1", "--option", "retreat=0", "--option", "max_steps=40"]
    assert _run(command) == 0
    header, lines = read_plans(out)
    assert header["settings"]["planner"] == "kg-b-fast" and header["settings"]["options"] == {"retreat": 0.0, "max_steps": 40}
    assert len(lines) == 2
