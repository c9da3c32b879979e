"""``kgp simulate`` and ``kgp bench --dynamic`` end to end, in this process (``kgp.cli._run``)."""

from __future__ import annotations

import csv
import json
import subprocess

import pytest
from scenario import GOAL, START, WORKSPACE, crossing_motion

from kgp.human import write_motion_csv
from kgp.world.workspace import save_workspace


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The crossing as files: workspace YAML, motion CSV, and an untrained tiny checkpoint (a valid ``--model``)."""
    from kgp.model import KGNet, ModelConfig, save_checkpoint

    root = tmp_path_factory.mktemp("crossing")
    save_workspace(WORKSPACE, root / "crossing.yaml")
    write_motion_csv(crossing_motion(leave_at=2.0), root / "motion.csv")
    save_checkpoint(root / "tiny.pt", KGNet(ModelConfig(hidden=8, layers=1, robot="ur5e")))
    return root


@pytest.fixture
def kgp(capfd):
    from kgp.cli import _run

    def run(*args: str) -> subprocess.CompletedProcess:
        capfd.readouterr()
        code = _run([str(a) for a in args])
        out, err = capfd.readouterr()
        return subprocess.CompletedProcess(list(args), code, out, err)

    return run


def q(values) -> str:
    return ",".join(repr(float(v)) for v in values)


def test_simulate_writes_the_episode_and_its_gif(files, kgp):
    common = ("simulate", "-w", files / "crossing.yaml", "--human", files / "motion.csv", "--start", q(START),
              "--goal", q(GOAL), "--model", files / "tiny.pt", "--episode-time", "8",
              "--replan-time", "2")  # the wiring is under test, not whether a re-plan beats 40 ms on a loaded machine
    done = kgp(*common, "--out", files / "run.json", "--render", files / "run.gif", "--fps", "4")
    assert done.returncode == 0, done.stderr
    episode = json.loads((files / "run.json").read_text())
    assert episode["format"] == "kgp-episode/1" and episode["status"] == "reached" and episode["contacts"] == 0
    assert episode["replans"] and episode["trajectory"]["configurations"][-1] == list(GOAL)
    assert (files / "run.gif").read_bytes()[:6] == b"GIF89a"
    blind = kgp(*common, "--no-replan")
    assert blind.returncode == 1 and "collision" in blind.stdout
    refused = kgp(*common, "--out", files / "run.json")
    assert refused.returncode == 2 and "--force" in refused.stderr


def test_bench_dynamic_writes_the_report(files, kgp, tmp_path):
    out = tmp_path / "dyn"
    done = kgp("bench", "--dynamic", "-w", files / "crossing.yaml", "--human", files / "motion.csv", "--episodes", "2",
               "--model", files / "tiny.pt", "--time-limit", "4", "--out", out)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["planners"]) == ["kg-b", "kg-hybrid", "never-replan", "rrtconnect-replan"]
    assert summary["format"] == "kgp-bench-dynamic-summary/1" and summary["episodes"] == 2
    with open(out / "runs.csv", newline="") as handle:
        runs = list(csv.DictReader(handle))
    assert len(runs) == 8 and {r["replan"] for r in runs if r["planner"] == "never-replan"} == {"false"}
    assert (out / "summary.md").read_text().startswith("# Dynamic benchmark summary")
    with open(out / "replans.csv", newline="") as handle:
        assert next(csv.reader(handle)) == ["planner", "episode", "time_s", "latency_s", "success", "scope"]
    wrong = kgp("bench", "--dynamic", "-w", files / "crossing.yaml", "--human", files / "motion.csv", "--planners", "astar",
                "--out", out)
    assert wrong.returncode == 2 and "unknown dynamic benchmark row" in wrong.stderr


def test_simulate_from_a_stream_matches_the_file(files, kgp, monkeypatch, tmp_path):
    """The arm streamed as JSON lines on standard input: the same episode as from the motion file (same
    trajectory, contacts, re-plans)."""
    import io

    from kgp.files.formats import STREAM_FIELDS
    from kgp.human import read_motion_csv

    common = ("simulate", "-w", files / "crossing.yaml", "--start", q(START), "--goal", q(GOAL), "--model",
              files / "tiny.pt", "--episode-time", "3", "--timed", "--replan-time", "2")
    from_file = kgp(*common, "--human", files / "motion.csv", "--out", tmp_path / "file.json")
    motion = read_motion_csv(files / "motion.csv")
    lines = [json.dumps(dict(zip(STREAM_FIELDS, [t, *pose.ravel().tolist()]))) for t, pose in zip(motion.times, motion.joints)]
    monkeypatch.setattr("sys.stdin", io.StringIO("\n".join(lines) + "\n"))
    from_stdin = kgp(*common, "--stream", "-", "--out", tmp_path / "stdin.json")
    documents = []  # (the CSV tailed as it grows: tests/human/test_stream.py)
    for done, name in ((from_file, "file"), (from_stdin, "stdin")):
        assert done.returncode == from_file.returncode, done.stderr
        documents.append(json.loads((tmp_path / f"{name}.json").read_text()))
    for document in documents[1:]:
        assert document["trajectory"] == documents[0]["trajectory"] and document["status"] == documents[0]["status"]
        assert [r["success"] for r in document["replans"]] == [r["success"] for r in documents[0]["replans"]]
    assert documents[0]["contacts"] == 0 and documents[0]["replans"]
    bad = kgp(*common, "--human", files / "motion.csv", "--stream", "-")
    assert bad.returncode == 2 and "--motion" in bad.stderr
    monkeypatch.setattr("sys.stdin", io.StringIO('{"t": 0}\n'))
    broken = kgp(*common, "--stream", "-")
    assert broken.returncode == 2 and "line 1" in broken.stderr and "Traceback" not in broken.stderr
