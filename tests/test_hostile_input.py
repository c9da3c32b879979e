"""Issue 16: hostile and clumsy input. One test (or parametrized case) per defect of the issue.

Every bad input must end in exit 2 with one line on stderr, quickly and in bounded
memory, leaving every file as it was; nothing is silently wrong (a dropped obstacle),
lost (two writers on one output) or unbounded (an alias bomb, a billion problems).
Numbers in the test names follow the issue's defect list.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import SHIPPED
from kgp.cli import _run
from kgp.collision import CollisionChecker
from kgp.errors import FormatError, WorkspaceError
from kgp.oracle.dataset import read_dataset
from kgp.oracle.journal import journal_path
from kgp.robot import UR5E
from kgp.world.workspace import MAX_OBSTACLES, Box, Workspace, load_workspace
from learning_data import make_dataset

WS01 = SHIPPED / "train" / "ws01.yaml"
TABLE_YAML = """\
format: kgp-workspace/1
name: cell
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
"""


def kgp(capsys, *argv: str) -> tuple[int, str, str]:
    """Run ``kgp ARGV`` in this process; (exit code, stdout, stderr)."""
    capsys.readouterr()
    code = _run([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def refused(capsys, *argv: str, match: str = "") -> str:
    """Assert ``kgp ARGV`` exits 2 with exactly one short stderr line (containing ``match``); return it."""
    code, _, err = kgp(capsys, *argv)
    lines = err.splitlines()
    assert code == 2, (code, err[-2000:])
    assert err.endswith("\n") and len(lines) == 1, err[-2000:]  # not even an empty line before it
    assert lines[0].startswith("kgp: error: ") and len(lines[0]) <= 400, err[-2000:]
    assert match in lines[0], lines[0]
    return lines[0]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return make_dataset(tmp_path_factory.mktemp("hostile-data"), per=6, names=("ws01", "small"), test_every=3)


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory) -> Path:
    from kgp.model import KGNet, ModelConfig, save_checkpoint

    path = tmp_path_factory.mktemp("hostile-model") / "tiny.pt"
    save_checkpoint(path, KGNet(ModelConfig(hidden=8, layers=1, robot="ur5e")))
    return path


def damaged(dataset: Path, tmp_path: Path, edit) -> Path:
    """A copy of ``dataset`` with ``edit(h5py.File)`` applied."""
    copy = tmp_path / "damaged.h5"
    shutil.copy(dataset, copy)
    with h5py.File(copy, "r+") as f:
        edit(f)
    return copy


def replace_dataset(f, key: str, data) -> None:
    del f[key]
    f.create_dataset(key, data=data)


# -- 1: a huge obstacle is never dropped -----------------------------------------------------
@pytest.mark.parametrize(
    ("box", "match"),
    [
        ("{name: wall, center: [0.4, 0, 0], size: [0.1, 1.0e+308, 1.0e+308]}", "size must be 3 positive numbers in [0.001, 100] m"),
        ("{name: wall, center: [0.4, 0, 0], size: [0.1, 101, 1]}", "size must be"),
        ("{name: speck, center: [0.4, 0, 0.5], size: [0.0001, 0.1, 0.1]}", "size must be"),
        ("{name: far, center: [1.0e+200, 0, 0], size: [1, 1, 1]}", "center must be 3 numbers in [-100, 100] m"),
        ("{name: tilted, center: [0.5, 0, 0.5], size: [0.1, 0.1, 0.1], rpy: [0, 1.0e+300, 0]}", "rpy must be 3 angles"),
    ],
)
def test_1_unrepresentable_boxes_are_refused_at_load(tmp_path, capsys, box, match):
    path = tmp_path / "w.yaml"
    path.write_text(TABLE_YAML + f"- {box}\n")
    refused(capsys, "workspace", "check", path, "--samples", "10", "--pairs", "0", match=match)


def test_1_the_largest_allowed_boxes_are_never_dropped_by_the_checker(rng):
    """Property: a slab (up to the 100 m limit) that holds a piece of the arm the checker sees makes that configuration invalid."""
    tried = 0
    for trial in range(60):
        q = rng.uniform(-np.pi, np.pi, 6)
        point = UR5E.joint_positions(q)[rng.integers(1, 7)]
        with CollisionChecker(Workspace(name="probe", obstacles=(Box("probe", tuple(point), (0.03, 0.03, 0.03)),), robot="ur5e")) as checker:
            if checker.is_valid(q):  # this point is not on the arm's collision model
                continue
        axis = int(np.argmax(np.abs(point - np.array([0.0, 0.0, 0.1]))))  # the slab stays clear of the base
        if abs(point[axis]) < 0.12:
            continue
        size = np.exp(rng.uniform(np.log(0.05), np.log(100.0), 3))
        size[rng.integers(3)] = 100.0
        size[axis] = 0.03
        offset = rng.uniform(-0.5, 0.5, 3) * np.maximum(size - 0.03, 0.0)
        offset[axis] = 0.0
        slab = Box("slab", center=tuple(point + offset), size=tuple(size))
        try:
            workspace = Workspace(name="w", obstacles=(slab,), robot="ur5e")
        except WorkspaceError:  # swallows the base: refused, never dropped
            continue
        with CollisionChecker(workspace) as checker:
            assert not checker.is_valid(q), (trial, slab)
        tried += 1
    assert tried >= 10


def test_1_a_start_behind_a_100_m_wall_is_in_collision(tmp_path, capsys):
    path = tmp_path / "wall.yaml"
    path.write_text(TABLE_YAML + "- {name: wall, center: [0.4, 0, 0], size: [0.1, 100, 100]}\n")
    # free without the wall (the table alone); the forearm reaches past x = 0.4
    start = "3.1,-1.2,1.0,-1.4,-1.57,0"
    line = refused(capsys, "plan", "-w", path, "--planner", "rrt", "--start", start, "--goal", "0,-1.6,1.6,0,0,0",
                   "--time", "1", match="--start is in collision")
    assert "wall" in line


# -- 2: alias bombs and long echoes ------------------------------------------------------------
BOMB = textwrap.dedent("""\
    a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
    b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
    c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
    d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
    e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
    f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
    g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
    h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
    i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
    """)


@pytest.mark.parametrize("where", ["name", "box name", "center"])
def test_2_an_alias_bomb_is_refused_before_it_expands(tmp_path, capsys, where):
    bomb = "".join("  " + line + "\n" for line in BOMB.splitlines())
    if where == "name":
        text = TABLE_YAML.replace("name: cell", "name:\n" + bomb.replace("  a:", "  a:", 1))
    elif where == "box name":
        text = TABLE_YAML + "- center: [0.5, 0.3, 0.3]\n  size: [0.1, 0.1, 0.1]\n  name:\n" + "".join("    " + line + "\n" for line in BOMB.splitlines())
    else:
        text = TABLE_YAML + "- name: x\n  size: [0.1, 0.1, 0.1]\n  center:\n" + "".join("    " + line + "\n" for line in BOMB.splitlines())
    path = tmp_path / "bomb.yaml"
    path.write_text(text)
    began = time.perf_counter()
    refused(capsys, "workspace", "check", path, match="anchors and aliases")
    assert time.perf_counter() - began < 10


def test_2_an_alias_bomb_in_a_datasets_workspace_attribute_is_refused(dataset, tmp_path, capsys):
    def edit(f):
        f["workspaces/ws01"].attrs["yaml"] = "name:\n" + "".join("  " + line + "\n" for line in BOMB.splitlines())

    copy = damaged(dataset, tmp_path, edit)
    refused(capsys, "oracle", "info", copy, match="anchors and aliases")


def test_2_a_huge_name_is_echoed_short(tmp_path, capsys):
    path = tmp_path / "long.yaml"
    path.write_text(TABLE_YAML.replace("name: cell", "name: " + "x" * 100_000))
    line = refused(capsys, "workspace", "check", path, match="the workspace name must be")
    assert len(line) < 400


# -- 3: one writer per output ------------------------------------------------------------------
HOLD = "import sys, time; from kgp.files.atomic import output_lock; cm = output_lock(sys.argv[1], folder=sys.argv[2] == '1'); cm.__enter__(); print('held', flush=True); time.sleep(120)"


def holder(target: Path, folder: bool) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(target), "1" if folder else "0"], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_3_a_second_oracle_writer_is_refused_and_a_dead_holder_leaves_no_stale_lock(dataset, tmp_path, capsys):
    out = tmp_path / "C.h5"
    shutil.copy(dataset, out)
    journal_path(out).write_text('{"format": "kgp-oracle-journal/1"}\n')  # stands for the first run's journal
    proc = holder(out, folder=False)
    before = snapshot(tmp_path)
    try:
        line = refused(capsys, "oracle", "--workspaces", "1", "--per", "5", "--time", "0.2", "--out", out,
                       match="is being written by another kgp process")
        assert f"pid {proc.pid}" in line
        assert snapshot(tmp_path) == before  # the journal is still there, the file unchanged
    finally:
        proc.kill()  # kill -9: the kernel drops the lock
        proc.wait()
    from kgp.files.atomic import output_lock

    with output_lock(out):  # not stale
        pass


@pytest.mark.parametrize("command", ["bench", "train"])
def test_3_a_second_bench_or_train_writer_is_refused(dataset, tiny_model, tmp_path, capsys, command):
    out = tmp_path / "run"
    proc = holder(out, folder=True)
    try:
        if command == "bench":
            argv = ["bench", "--data", dataset, "--model", tiny_model, "--planners", "kg-b", "--against", "rrt",
                    "--limit", "1", "--max-time", "0.2", "--out", out, "--jobs", "1"]
        else:
            argv = ["train", "--data", dataset, "--out", out, "--epochs", "1", "--hidden", "8", "--layers", "1"]
        line = refused(capsys, *argv, match="is being written by another kgp process")
        assert f"pid {proc.pid}" in line
    finally:
        proc.kill()
        proc.wait()


# -- 4: names that break files -----------------------------------------------------------------
@pytest.mark.parametrize("name", ["cell/a", ".", "..", "-rf", "a b", "x" * 65, "", "tab\there", "ü"])
def test_4_names_outside_the_documented_set_are_refused(tmp_path, capsys, name):
    path = tmp_path / "w.yaml"
    path.write_text(TABLE_YAML.replace("name: cell", f"name: {json.dumps(name)}"))
    refused(capsys, "workspace", "check", path, match="the workspace name must be 1-64 characters")
    path.write_text(TABLE_YAML.replace("name: table", f"name: {json.dumps(name)}"))
    refused(capsys, "workspace", "check", path, match="an obstacle name must be 1-64 characters")


def test_4_a_dataset_group_whose_yaml_names_another_workspace_is_refused(dataset, tmp_path, capsys):
    def edit(f):
        f["workspaces/ws01"].attrs["yaml"] = f["workspaces/ws01"].attrs["yaml"].replace("name: ws01", "name: other")

    refused(capsys, "oracle", "info", damaged(dataset, tmp_path, edit), match="holds a workspace named 'other'")


# -- 5: nothing overwritten without --force ----------------------------------------------------
def test_5_bench_keeps_reports_that_no_journal_accounts_for(dataset, tiny_model, tmp_path, capsys):
    out = tmp_path / "bench"
    out.mkdir()
    (out / "runs.csv").write_text("someone's results\n")
    (out / "summary.md").write_text("someone's summary\n")
    before = snapshot(out)
    argv = ["bench", "--data", dataset, "--model", tiny_model, "--planners", "kg-b", "--against", "rrt",
            "--limit", "1", "--max-time", "0.2", "--out", out, "--jobs", "1"]
    refused(capsys, *argv, match="pass --force to overwrite")
    assert snapshot(out) == before
    assert kgp(capsys, *argv, "--force")[0] == 0
    assert "someone's" not in (out / "runs.csv").read_text()


def test_5_bench_dynamic_keeps_existing_reports(tmp_path, capsys):
    out = tmp_path / "dyn"
    out.mkdir()
    (out / "summary.json").write_text("{}\n")
    before = snapshot(out)
    refused(capsys, "bench", "--dynamic", "-w", SHIPPED / "dynamic" / "ws01-worker.yaml", "--episodes", "1", "--out", out,
            match="pass --force to overwrite")
    assert snapshot(out) == before


def test_5_demo_refuses_before_planning(tmp_path, capsys):
    (tmp_path / "kgp-demo.gif").write_bytes(b"GIF89a someone's")
    began = time.perf_counter()
    refused(capsys, "demo", "--out", tmp_path, "--queries", "1", "--workspaces", "1", match="pass --force to overwrite")
    assert time.perf_counter() - began < 20
    assert (tmp_path / "kgp-demo.gif").read_bytes() == b"GIF89a someone's"


@pytest.mark.parametrize("held", ["best.pt", "train_log.csv"])
def test_5_train_keeps_a_run_folder_without_last_pt(dataset, tmp_path, capsys, held):
    out = tmp_path / "run"
    out.mkdir()
    (out / held).write_bytes(b"someone's")
    refused(capsys, "train", "--data", dataset, "--out", out, "--epochs", "1", "--hidden", "8", "--layers", "1",
            match="--resume to continue that run or --force")
    assert (out / held).read_bytes() == b"someone's"


def test_5_plan_refuses_the_same_file_for_out_and_render(tmp_path, capsys):
    target = tmp_path / "x"
    refused(capsys, "plan", "-w", WS01, "--planner", "rrt", "--out", target, "--render", tmp_path / "." / "x",
            match="--out and --render are the same file")
    assert not target.exists()


# -- 6: duplicate keys -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text",
    [
        TABLE_YAML + "obstacles:\n- {name: wall, center: [0.4, 0, 0.3], size: [0.1, 1, 0.6]}\n",
        TABLE_YAML.replace("  size: [1.4, 1.6, 0.06]", "  size: [1.4, 1.6, 0.06]\n  size: [0.1, 0.1, 0.01]"),
        TABLE_YAML.replace("name: cell", "name: cell\nname: other"),
    ],
    ids=["obstacles twice", "size twice in a box", "name twice"],
)
def test_6_duplicate_keys_are_refused_at_every_level(tmp_path, capsys, text):
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    refused(capsys, "workspace", "check", path, match="is given twice")


# -- 7: a torn first journal record ------------------------------------------------------------
def test_7_bench_recovers_from_a_torn_first_record(dataset, tmp_path):
    from kgp.bench.problems import dataset_problems
    from kgp.bench.runner import JOURNAL_NAME, BenchSettings, read_journal, run_bench

    problems = dataset_problems(dataset, limit=2)
    settings = BenchSettings(rows=("rrt",), max_time_s=0.3, source=problems.source, resolution_rad=problems.resolution_rad)
    out = tmp_path / "b"
    run_bench(out, problems, settings, jobs=1)
    journal = out / JOURNAL_NAME
    lines = journal.read_text().splitlines(keepends=True)
    journal.write_text(lines[0] + lines[1][: len(lines[1]) // 2])  # killed while writing the first record
    assert len(run_bench(out, problems, settings, jobs=1).outcomes) == 2
    assert len(run_bench(out, problems, settings, jobs=1).outcomes) == 2  # and again: no damaged line
    assert len(read_journal(journal)[1]) == 2


def test_7_oracle_recovers_from_a_torn_first_record(tmp_path):
    from kgp.oracle.dataset import OracleSettings
    from kgp.oracle.run import resolve_workspaces, run_oracle

    out = tmp_path / "o.h5"
    settings = OracleSettings(time_limit_s=0.2, robot="ur5e")
    workspaces = resolve_workspaces(["1"])
    run_oracle(out, workspaces, 1, settings, jobs=1)
    record = json.dumps(read_dataset(out).records()[0].to_json())
    header = json.dumps({"format": "kgp-oracle-journal/1", "settings": settings.to_attrs()})
    out.unlink()
    journal_path(out).write_text(header + "\n" + record[: len(record) // 2])
    assert run_oracle(out, workspaces, 2, settings, jobs=1).total == 2
    assert run_oracle(out, workspaces, 2, settings, jobs=1).total == 2


# -- 8: damaged but plausible datasets ---------------------------------------------------------
DAMAGE = {
    "offsets fall": (lambda f: replace_dataset(f, "paths/offsets", f["paths/offsets"][()][::-1].copy()), "/paths/offsets must rise"),
    "offsets negative": (lambda f: replace_dataset(f, "paths/offsets", np.r_[0, -3, f["paths/offsets"][()][2:]]), "/paths/offsets must rise"),
    "waypoints 1e308": (lambda f: replace_dataset(f, "paths/waypoints", np.full(f["paths/waypoints"].shape, 1e308)), "/paths/waypoints holds values"),
    "index all equal": (lambda f: replace_dataset(f, "problems/index", np.zeros(f["problems/index"].shape, dtype=np.int64)), "repeated (workspace, index)"),
    "NaN start": (lambda f: replace_dataset(f, "problems/start", np.full(f["problems/start"].shape, np.nan)), "/problems/start holds values"),
    "start as text": (lambda f: replace_dataset(f, "problems/start", np.array(["a"] * len(f["problems/start"]), dtype="S1")), "expected numbers"),
    "start (P, 3)": (lambda f: replace_dataset(f, "problems/start", f["problems/start"][()][:, :3].copy()), "/problems/start has shape"),
    "index as float": (lambda f: replace_dataset(f, "problems/index", f["problems/index"][()].astype(float)), "expected integers"),
    "status odd": (lambda f: replace_dataset(f, "problems/status", np.array([b"won"] * len(f["problems/status"]), dtype=h5py.string_dtype())), "/problems/status holds"),
    "offsets a group": (lambda f: (f.__delitem__("paths/offsets"), f.create_group("paths/offsets")), "expected integers"),
    "shape claims 1e12": (lambda f: f.create_dataset("problems/huge", shape=(10**12,), dtype="f8"), "claims more data than the file holds"),
}


@pytest.mark.parametrize("case", sorted(DAMAGE))
def test_8_damaged_datasets_are_refused_when_opened(dataset, tmp_path, capsys, case):
    edit, match = DAMAGE[case]
    copy = damaged(dataset, tmp_path, edit)
    with pytest.raises(FormatError, match=match.replace("(", r"\(").replace(")", r"\)")):
        read_dataset(copy)
    before = snapshot(tmp_path)
    refused(capsys, "oracle", "info", copy, match="damaged")
    refused(capsys, "train", "--data", copy, "--out", tmp_path / "run", "--epochs", "1", "--hidden", "8", "--layers", "1")
    assert snapshot(tmp_path) == before  # no run folder, no journal, the file unchanged


#: Flipped bytes (offset, value) of a 17,888-byte dataset from ``make_dataset(per=4, names=("ws01", "small"), test_every=2)``
#: that sent libhdf5 into an endless loop reading the root attributes (found by tests/fuzz: KGP_FUZZ_EXAMPLES=300 KGP_FUZZ_SEED=1).
HDF5_LOOP = [(464, 203), (973, 214), (3287, 89), (3456, 234), (5024, 228), (5442, 111), (5888, 250), (8038, 102), (9179, 164),
             (9490, 160), (9885, 228), (10366, 163), (10516, 26), (10757, 31), (11174, 253), (11780, 176), (12680, 155),
             (13396, 185), (15158, 163), (15873, 165), (15961, 198), (17568, 63), (17572, 201), (17581, 123)]


def test_8_a_file_that_hangs_the_hdf5_library_is_refused_in_bounded_time(tmp_path):
    source = make_dataset(tmp_path, per=4, names=("ws01", "small"), test_every=2)
    data = bytearray(source.read_bytes())
    for offset, value in HDF5_LOOP:
        if offset < len(data):
            data[offset] = value
    bad = tmp_path / "loop.h5"
    bad.write_bytes(bytes(data))
    env = dict(os.environ, KGP_HDF5_DEADLINE_S="3")
    began = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "kgp", "oracle", "info", str(bad)], capture_output=True, text=True, timeout=90, env=env)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and proc.stderr.startswith("kgp: error: "), proc.stderr
    assert time.perf_counter() - began < 60


def test_8_training_stops_with_one_line_when_the_loss_is_not_finite(dataset, tmp_path, capsys):
    out = tmp_path / "run"
    code, _, err = kgp(capsys, "train", "--data", dataset, "--out", out, "--epochs", "3", "--hidden", "8", "--layers", "1",
                       "--lr", "1e30", "--batch-size", "2")
    lines = err.strip().splitlines()  # the progress bar's lines, then the one error line
    assert code == 2 and lines[-1].startswith("kgp: error: ") and "loss is not finite" in lines[-1], err
    assert "nan" not in (out / "train_log.csv").read_text().lower() if (out / "train_log.csv").exists() else True


# -- 9: user input is exit 2, not "internal error"; nothing is left behind ----------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "-w", WS01, "--planner", "rrt", "--seed", "-1"],
        ["plan", "-w", WS01, "--planner", "rrt", "--seed", "100000000000000000000000"],
        ["plan", "-w", WS01, "--planner", "rrt", "--time", "inf"],
        ["plan", "-w", WS01, "--planner", "rrt", "--time", "nan"],
        ["train", "--data", "{data}", "--out", "{tmp}/run", "--seed", "-1"],
        ["train", "--data", "{data}", "--out", "{tmp}/run", "--step", "inf"],
        ["train", "--data", "{data}", "--out", "{tmp}/run", "--epochs", "1" + "0" * 30],
        ["bench", "--data", "{data}", "--out", "{tmp}/b", "--seed", "-1"],
        ["bench", "--data", "{data}", "--out", "{tmp}/b", "--max-time", "inf"],
        ["oracle", "--workspaces", "1", "--per", "1", "--out", "{tmp}/o.h5", "--time", "inf"],
        ["oracle", "--workspaces", "1", "--per", "1", "--out", "{tmp}/o.h5", "--seed", "-1"],
    ],
    ids=lambda argv: " ".join(str(a) for a in argv[:1] + argv[-2:]),
)
def test_9_bad_options_are_one_line_and_leave_nothing_behind(dataset, tmp_path, capsys, argv):
    argv = [str(a).replace("{data}", str(dataset)).replace("{tmp}", str(tmp_path)) for a in argv]
    refused(capsys, *argv)
    assert list(tmp_path.iterdir()) == []


def test_9_a_yaml_integer_of_400_digits_is_refused(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text(TABLE_YAML.replace("[0.55, 0.0, -0.03]", "[0.55, 0.0, 1" + "0" * 400 + "]"))
    refused(capsys, "workspace", "check", path, match="an integer of 401 digits")


def test_9_a_checkpoint_whose_config_is_a_list_is_refused(tmp_path, capsys):
    import torch

    path = tmp_path / "list.pt"
    torch.save({"format": "kgp-model/1", "robot": "ur5e", "config": [1, 2], "state_dict": {}}, path)
    refused(capsys, "plan", "-w", WS01, "--model", path, match="config and state_dict must be mappings")


# -- 10: caught early ----------------------------------------------------------------------------
def test_10_train_out_at_a_file_fails_before_the_first_epoch(dataset, tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("not a folder\n")
    code, _, err = kgp(capsys, "train", "--data", dataset, "--out", target, "--epochs", "1", "--hidden", "8", "--layers", "1")
    assert code == 2 and "cannot write" in err and "epoch" not in err, err
    assert target.read_text() == "not a folder\n"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_10_train_out_in_a_read_only_folder_fails_before_the_first_epoch(dataset, tmp_path, capsys):
    locked = tmp_path / "ro"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        code, _, err = kgp(capsys, "train", "--data", dataset, "--out", locked / "run", "--epochs", "1")
        assert code == 2 and "cannot write" in err and "epoch" not in err, err
    finally:
        locked.chmod(0o755)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["oracle", "--workspaces", "1", "--per", "1000000000", "--out", "{tmp}/o.h5"], "--per must be an integer in [0, 100000]"),
        (["oracle", "--workspaces", "100000000", "--per", "1", "--out", "{tmp}/o.h5"], "--workspaces must be an integer in [0, 1000]"),
        (["bench", "-w", str(WS01), "--per", "100000000", "--out", "{tmp}/b", "--planners", "kg-b"], "--per must be an integer in [1, 10000]"),
    ],
)
def test_10_huge_counts_are_refused_at_once(tmp_path, capsys, argv, match):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    began = time.perf_counter()
    refused(capsys, *argv, match=match)
    assert time.perf_counter() - began < 20
    assert list(tmp_path.iterdir()) == []


def boxes_yaml(count: int) -> str:
    rows = [f"- {{name: b{i}, center: [{-3 - (i % 50) * 0.1:.2f}, {(i // 50) * 0.1 - 2:.2f}, 0.5], size: [0.05, 0.05, 0.05]}}"
            for i in range(count)]
    return TABLE_YAML + "\n".join(rows) + "\n"


def test_10_ten_thousand_boxes_are_refused_at_once(tmp_path, capsys):
    path = tmp_path / "many.yaml"
    path.write_text(boxes_yaml(10_000))
    began = time.perf_counter()
    refused(capsys, "workspace", "check", path, match="a workspace file holds at most")  # by its size, unread
    path.write_text(boxes_yaml(MAX_OBSTACLES + 1))
    refused(capsys, "workspace", "check", path, match=f"a workspace holds at most {MAX_OBSTACLES}")
    assert time.perf_counter() - began < 10


def test_10_the_time_limit_holds_at_the_obstacle_cap(tmp_path, capsys):
    path = tmp_path / "cap.yaml"
    path.write_text(boxes_yaml(MAX_OBSTACLES - 1))
    assert len(load_workspace(path).obstacles) == MAX_OBSTACLES
    began = time.perf_counter()
    code, out, err = kgp(capsys, "plan", "-w", path, "--planner", "rrtstar", "--time", "1")
    assert code in (0, 1), err
    # checker setup and the query are outside the planner's limit; the bound is generous for a shared machine
    assert time.perf_counter() - began < 30


# -- 11: Ctrl-C and warnings ----------------------------------------------------------------------
def interrupt(args: list[str], ready, timeout: float = 90) -> subprocess.CompletedProcess:
    """Start ``kgp ARGS``, wait for ``ready()``, send Ctrl-C to its process group; return the result."""
    proc = subprocess.Popen([sys.executable, "-m", "kgp", *map(str, args)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), start_new_session=True)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not ready() and proc.poll() is None:
            time.sleep(0.1)
        time.sleep(0.5)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return subprocess.CompletedProcess(args, proc.returncode, "", err)


def test_11_ctrl_c_on_train_says_interrupted(dataset, tmp_path):
    out = tmp_path / "run"
    result = interrupt(["train", "--data", dataset, "--out", out, "--epochs", "100000", "--hidden", "8", "--layers", "1"],
                       ready=lambda: (out / "last.pt").exists())
    assert result.returncode == 130, result.stderr
    assert result.stderr.strip().splitlines()[-1] == "kgp: interrupted"
    assert "Traceback" not in result.stderr


def test_11_ctrl_c_on_bench_says_interrupted_and_leaks_no_semaphore(dataset, tmp_path):
    out = tmp_path / "b"
    # RRT* rows without a neural row to match run out their 3 s on every problem (~25 s in all): the run
    # cannot end before the Ctrl-C (with kg-b and RRT it sometimes did, now that checks are fast, and
    # killpg found no process)
    result = interrupt(["bench", "--data", dataset, "--split", "all", "--planners", "none",
                        "--against", "rrtstar", "--max-time", "3", "--out", out, "--jobs", "2"],
                       ready=lambda: (out / "runs.jsonl").exists() and len((out / "runs.jsonl").read_text().splitlines()) >= 2)
    assert result.returncode == 130, result.stderr
    assert result.stderr.strip().splitlines()[-1] == "kgp: interrupted", result.stderr
    assert "leaked" not in result.stderr and "Traceback" not in result.stderr


def test_11_a_protocol_4_pickle_gives_one_line_and_no_warning(tmp_path):
    """As the user sees it: torch's UserWarning about the pickle protocol would come before the error line."""
    import pickle

    path = tmp_path / "p4.pt"
    path.write_bytes(pickle.dumps({"format": "kgp-model/1"}, protocol=4))
    proc = subprocess.run([sys.executable, "-m", "kgp", "plan", "-w", str(WS01), "--model", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith("kgp: error: ") and "not a readable kgp checkpoint" in proc.stderr
