"""`kgp bench --problems DIR`: every problem file of a folder, each in its own workspace, resumable."""

from __future__ import annotations

import dataclasses
import json

import pytest
import yaml

from kgp.bench.problems import file_problems
from kgp.bench.report import read_runs_csv
from kgp.errors import InputError
from kgp.world.workspace import Box, save_workspace
from test_problem import IN_THE_PILLAR, TURNED, UPRIGHT, cell

#: A second free pair in :func:`cell`, round the pillar's other side.
AROUND = ([-1.0, -1.57, 0.0, -1.57, 0.0, 0.0], [2.5, -1.2, 1.2, -1.5, -1.5, 0.0])


def problem(folder, file, workspace, start, goal):
    data = {"format": "kgp-problem/1", "name": file, "workspace": workspace, "start": list(start), "goal": list(goal)}
    (folder / f"{file}.yaml").write_text(yaml.safe_dump(data))


@pytest.fixture()
def folder(tmp_path):
    problems = tmp_path / "problems"
    problems.mkdir()
    save_workspace(cell(), problems / "pcell.yaml")  # a workspace file beside the problems: skipped
    other = dataclasses.replace(cell(), name="open", obstacles=(Box("table", (0.0, 0.0, -0.05), (1.6, 1.6, 0.1)),))
    save_workspace(other, tmp_path / "open.yaml")
    problem(problems, "a", "pcell.yaml", UPRIGHT, TURNED)
    problem(problems, "b", "../open.yaml", UPRIGHT, TURNED)
    problem(problems, "c", "pcell.yaml", *AROUND)
    return problems


def test_problems_are_numbered_per_workspace_and_interleaved(folder):
    problems = file_problems(folder)
    assert [(p.workspace, p.index) for p in problems.problems] == [("pcell", 0), ("open", 0), ("pcell", 1)]
    assert set(problems.workspaces) == {"pcell", "open"} and problems.source.startswith(f"problems:{folder} (sha256 ")
    assert list(problems.problems[2].start) == AROUND[0]


def test_a_problem_in_collision_is_kept_and_named_and_a_malformed_file_or_two_layouts_of_one_name_are_refused(folder, tmp_path):
    problem(folder, "d", "pcell.yaml", IN_THE_PILLAR, TURNED)
    problems = file_problems(folder)
    assert [(p.workspace, p.index) for p in problems.problems] == [("pcell", 0), ("open", 0), ("pcell", 1), ("pcell", 2)]
    assert len(problems.refused) == 1 and problems.refused[0].startswith("d.yaml (pcell #2): the start is in collision (")
    assert "pillar" in problems.refused[0]
    assert file_problems(folder, limit=3).refused == ()  # a problem --limit leaves out is not named
    problem(folder, "e", "pcell.yaml", [7.0, -1.57, 0.0, -1.57, 0.0, 0.0], TURNED)  # the format holds ends within the limits
    with pytest.raises(InputError, match="e.yaml: .*start"):
        file_problems(folder)
    (folder / "e.yaml").unlink()
    save_workspace(dataclasses.replace(cell(), obstacles=cell().obstacles[:1]), tmp_path / "same-name.yaml")
    problem(folder, "f", "../same-name.yaml", UPRIGHT, TURNED)
    with pytest.raises(InputError, match="workspace 'pcell' differs from the one of that name"):
        file_problems(folder)


def test_cli_counts_a_problem_with_an_end_in_collision_as_refused_names_it_and_runs_the_rest(folder, tmp_path, capsys):
    """Beside the raw rrtconnect row, rrtconnect-simplify (MoveIt's default pipeline) keeps its simplification."""
    from kgp.cli import _run

    problem(folder, "d", "pcell.yaml", TURNED, IN_THE_PILLAR)
    out = tmp_path / "bench"
    argv = ["bench", "--problems", str(folder), "--planners", "none", "--against", "rrtconnect", "rrtconnect-simplify",
            "--max-time", "3", "--out", str(out), "--jobs", "1"]
    assert _run(argv) == 0, capsys.readouterr().err
    err = capsys.readouterr().err
    note = next(line for line in err.splitlines() if line.startswith("note: d.yaml"))  # one line, unwrapped
    assert note.startswith("note: d.yaml (pcell #2): the goal is in collision (") and note.endswith("); counted as refused")
    assert "pillar" in note
    records = read_runs_csv(out / "runs.csv")
    refused = {(r["workspace"], r["problem"], r["planner"]) for r in records if r["status"] == "refused"}
    assert refused == {("pcell", 2, "rrtconnect"), ("pcell", 2, "rrtconnect-simplify")}
    assert all(r["success"] for r in records if r["problem"] != 2 or r["workspace"] != "pcell")
    summary = json.loads((out / "summary.json").read_text())
    for row in ("rrtconnect", "rrtconnect-simplify"):
        assert summary["planners"][row]["refused"] == 1 and summary["planners"][row]["runs"] == 3
        assert summary["planners"][row]["success_rate"] == 1.0
    text = (out / "summary.md").read_text()
    assert "## Refused problems" in text and "- d.yaml (pcell #2): the goal is in collision (" in text
    assert summary["run"]["refused_problems"][0].startswith("d.yaml (pcell #2)")


def test_cli_benchmarks_the_folder_and_resumes(folder, tmp_path, capsys):
    from kgp.cli import _run

    out = tmp_path / "bench"
    argv = ["bench", "--problems", str(folder), "--planners", "none", "--against", "rrtconnect", "rrt",
            "--max-time", "3", "--out", str(out), "--jobs", "1"]
    assert _run(argv) == 0, capsys.readouterr().err
    records = read_runs_csv(out / "runs.csv")
    assert {(r["workspace"], r["problem"], r["planner"]) for r in records} == {
        (w, i, p) for w, i in (("pcell", 0), ("open", 0), ("pcell", 1)) for p in ("rrtconnect", "rrt")}
    assert all(r["success"] for r in records if r["planner"] == "rrtconnect")  # each solved path was re-validated
    summary = json.loads((out / "summary.json").read_text())
    assert summary["problems"] == 3 and summary["run"]["source"].startswith("problems:")
    capsys.readouterr()
    assert _run(argv) == 0  # resumed: nothing left to plan
    assert "0 run now" in capsys.readouterr().out
    renamed = ["--time" if arg == "--max-time" else arg for arg in argv]
    assert _run(renamed) == 0  # --time is the planning budget's name in every command; --max-time its alias here
    assert "0 run now" in capsys.readouterr().out
    problem(folder, "c", "pcell.yaml", AROUND[1], AROUND[0])  # a changed problem is not mixed in
    assert _run(argv) == 2
    assert "other settings" in capsys.readouterr().err
    assert _run(["bench", "--problems", str(folder), "-w", str(folder / "pcell.yaml"), "--out", str(tmp_path / "x")]) == 2
    assert "--problems takes its workspaces" in capsys.readouterr().err


def test_a_model_for_the_problems_robot_benchmarks_and_another_robots_is_refused(folder, tmp_path, capsys):
    """The workers load the checkpoint for the problems' robot (here the UR5's); the shipped UR5e model is refused first."""
    from kgp.cli import _run
    from kgp.model import KGNet, ModelConfig, save_checkpoint

    model = tmp_path / "ur5-tiny.pt"
    save_checkpoint(model, KGNet(ModelConfig(hidden=8, layers=1, robot="ur5")))
    out = tmp_path / "bench"
    rows = ["bench", "--problems", str(folder), "--planners", "kg-b-paper", "--against", "rrtconnect", "--max-time", "2", "--jobs", "1"]
    assert _run([*rows, "--model", str(model), "--out", str(out)]) == 0, capsys.readouterr().err
    assert {r["planner"] for r in read_runs_csv(out / "runs.csv")} == {"kg-b-paper", "rrtconnect"}
    capsys.readouterr()
    assert _run([*rows, "--model", "kg-static", "--out", str(tmp_path / "refused")]) == 2
    assert "checkpoint was trained for robot 'ur5e'; this needs 'ur5'" in capsys.readouterr().err
    assert not (tmp_path / "refused" / "runs.jsonl").exists()
    # kg-b's repair takes the UR5 (its own collision spheres): the row runs
    capsys.readouterr()
    argv = ["bench", "--problems", str(folder), "--planners", "kg-b", "--against", "rrtconnect", "--max-time", "2",
            "--model", str(model), "--out", str(tmp_path / "repair"), "--jobs", "1"]
    assert _run(argv) == 0, capsys.readouterr().err
    assert {r["planner"] for r in read_runs_csv(tmp_path / "repair" / "runs.csv")} == {"kg-b", "rrtconnect"}
