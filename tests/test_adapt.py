"""``kgp adapt``: a real oracle (RRT*) and a real fine-tuning of the shipped model on one cell, a handful of
problems and one epoch; the model it writes plans with ``kgp plan --model``; an interrupted run resumes.

Cells: a generated shelf (task regions: ``--queries mixed``) and the shipped unseen layout ``a`` (the default
queries, ``uniform``)."""

from __future__ import annotations

import dataclasses
import json

import pytest

from conftest import REPO
from kgp.adapt import AdaptSettings, adapt, work_folder
from kgp.adapt.work import ORACLE_FILE, STATE_FILE, TRAIN_DIR
from kgp.cli import _run
from kgp.model import load_checkpoint, load_model, sha256_file
from kgp.oracle.dataset import read_dataset
from kgp.planner.models import model_file
from kgp.scenes import make_workspace

CELL = REPO / "src" / "kgp" / "assets" / "workspaces" / "unseen" / "a.yaml"
#: A handful of problems, one epoch, one process: the budget never binds (no timing in the tests).
TINY = ("--problems", "6", "--epochs", "1", "--minutes", "10", "--jobs", "1", "--device", "cpu")


@pytest.fixture(scope="module")
def shelf_cell(tmp_path_factory):
    path = tmp_path_factory.mktemp("cell") / "shelf.yaml"
    path.write_text(make_workspace("shelf", 12345).to_yaml())
    return path


@pytest.fixture(scope="module")
def adapted(shelf_cell):
    """One tiny adaptation of the shelf through the CLI: the model's path."""
    out = shelf_cell.with_name("shelf.pt")
    assert _run(["adapt", "-w", str(shelf_cell), "--out", str(out), *TINY, "--queries", "mixed"]) == 0
    return out


def test_the_adapted_model_is_a_checkpoint_that_records_its_origin_and_plans(adapted, shelf_cell, tmp_path, capsys):
    record = load_checkpoint(adapted, "ur5e")["adapted"]
    base = model_file(None)
    assert record["from"] == {"path": str(base), "sha256": sha256_file(base)}
    assert record["cell"]["name"] == "shelf-12345" and record["cell"]["path"] == str(shelf_cell)
    assert record["problems"] == 6 and record["epochs"] == 1 and record["queries"] == "mixed"
    load_model(adapted, "ur5e")  # the network loads like any other checkpoint
    work = work_folder(adapted)
    assert (work / ORACLE_FILE).is_file() and (work / TRAIN_DIR / "best.pt").is_file()
    assert read_dataset(work / ORACLE_FILE).settings.queries == "mixed"
    assert json.loads((work / STATE_FILE).read_text())["phase"] == "done"
    capsys.readouterr()
    path = tmp_path / "path.json"
    assert _run(["plan", "-w", str(shelf_cell), "--planner", "kg-hybrid", "--model", str(adapted), "--out", str(path)]) == 0
    assert path.is_file()
    # the same command again: the adaptation is finished, nothing runs, the model stays
    digest = sha256_file(adapted)
    assert _run(["adapt", "-w", str(shelf_cell), "--out", str(adapted), *TINY, "--queries", "mixed"]) == 0
    assert "already done" in capsys.readouterr().out
    assert sha256_file(adapted) == digest


def test_an_interrupted_adaptation_resumes_without_planning_again(tmp_path):
    out = tmp_path / "cell.pt"
    settings = AdaptSettings(minutes=10, problems=6, epochs=1, jobs=1, device="cpu")

    def interrupt_at_training(event) -> None:
        if event.phase == "train":
            raise KeyboardInterrupt  # Ctrl-C once the oracle is done

    with pytest.raises(KeyboardInterrupt):
        adapt(CELL, out, settings, progress=interrupt_at_training)
    work = work_folder(out)
    state = json.loads((work / STATE_FILE).read_text())
    assert state["phase"] == "train" and state["problems"] == 6 and not out.exists()
    oracle = sha256_file(work / ORACLE_FILE)
    # the budget counts every run: say the oracle spent all of it; the rerun still trains one epoch of the 3 allowed
    (work / STATE_FILE).write_text(json.dumps({**state, "oracle_s": settings.budget_s}))
    phases = []
    result = adapt(CELL, out, dataclasses.replace(settings, epochs=3), progress=lambda event: phases.append(event.phase))
    assert read_dataset(work / ORACLE_FILE).settings.queries == "uniform"  # the default
    assert set(phases) == {"train"}  # the oracle did not run again
    assert sha256_file(work / ORACLE_FILE) == oracle
    assert result.problems == 6 and result.epochs == 1 and load_checkpoint(out, "ur5e")["adapted"]["problems"] == 6


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (("--minutes", "0"), "--minutes"),
        (("--problems", "0"), "--problems"),
        (("--epochs", "0"), "--epochs"),
        (("--device", "tpu"), "--device"),
        (("--model", "no-such-model.pt"), "no such checkpoint"),
        (("--model", "kg-dynamic"), "worker's arm"),
        (("--queries", "task"), "needs task regions"),
        (("--queries", "sometimes"), "unknown query mode"),
    ],
)
def test_bad_options_are_refused_in_one_line(tmp_path, capsys, extra, message):
    assert _run(["adapt", "-w", str(CELL), "--out", str(tmp_path / "m.pt"), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not work_folder(tmp_path / "m.pt").exists()


def test_bad_cells_and_outputs_are_refused(tmp_path, capsys, adapted, shelf_cell):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: kgp-workspace/1\nname: [\n")
    assert _run(["adapt", "-w", str(bad), "--out", str(tmp_path / "m.pt")]) == 2
    assert _run(["adapt", "-w", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "m.pt")]) == 2
    assert _run(["adapt", "-w", str(CELL), "--out", str(tmp_path)]) == 2  # a folder
    taken = tmp_path / "taken.pt"
    taken.write_bytes(b"someone's file")
    assert _run(["adapt", "-w", str(CELL), "--out", str(taken)]) == 2  # not ours: --force needed
    assert taken.read_bytes() == b"someone's file"
    # the finished adaptation's folder, asked to adapt with another seed: refused, nothing touched
    digest = sha256_file(adapted)
    assert _run(["adapt", "-w", str(shelf_cell), "--out", str(adapted), *TINY, "--queries", "mixed", "--seed", "1"]) == 2
    assert "holds an adaptation of cell 'shelf-12345'" in capsys.readouterr().err
    assert _run(["adapt", "-w", str(shelf_cell), "--out", str(adapted), *TINY, "--queries", "uniform"]) == 2
    assert sha256_file(adapted) == digest
