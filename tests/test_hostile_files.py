"""Issue 23: every file kgp reads or writes. One test (or parametrized case) per defect of the issue.

Inputs are read through one bounded reader (a regular file, at most its cap; FIFOs, devices
and folders refused unread); outputs go only to regular files or new paths, every pair of
one command's outputs is compared resolved, and a command writes all its outputs or none.
Robot files and MoveIt imports are refused in one line when no checker could trust them.
Numbers in the test names follow the issue's defect list. No test writes to a device node:
non-regular outputs are FIFOs and folders made in ``tmp_path``, and ``/dev/null`` is only
asked about (:func:`kgp.cli._common.refuse_overwrite`), never written.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import REPO, SHIPPED
from kgp.errors import FormatError, MotionError, OutputError
from learning_data import make_dataset
from test_hostile_input import TABLE_YAML, WS01, kgp, refused

URDF = REPO / "src" / "kgp" / "assets" / "ur5e.urdf"
MOVEIT = REPO / "tests" / "assets" / "moveit"
SCENE, REQUEST = MOVEIT / "cell_scene.yaml", MOVEIT / "cell_request.yaml"
BASE = "1.0,0.5,0.75,0.007882237934,0.023722144247,0.948688077107,0.315223829289"
START, GOAL = "-1.0,-1.2,1.0,-1.4,-1.57,0", "1.0,-1.2,1.0,-1.4,-1.57,0"


def fifo(tmp_path: Path, name: str) -> Path:
    path = tmp_path / name
    os.mkfifo(path)
    return path


def urdf_workspace(tmp_path: Path, text: str, name: str = "arm.urdf") -> Path:
    """A workspace YAML whose robot is the URDF ``text`` beside it."""
    (tmp_path / name).write_text(text)
    path = tmp_path / "w.yaml"
    path.write_text(TABLE_YAML.replace("robot: ur5e", f"robot: {name}"))
    return path


def import_argv(tmp_path: Path, *extra) -> list:
    return ["workspace", "import", SCENE, "--robot", "ur5", "--base", BASE, *extra]


# -- 3: a resumed bench --problems sees an edited robot ---------------------------------------------
def test_3_resuming_bench_problems_refuses_an_edited_urdf(tmp_path, capsys):
    (tmp_path / "arm.urdf").write_text(URDF.read_text())
    folder = tmp_path / "problems"
    folder.mkdir()
    (folder / "cell.yaml").write_text(TABLE_YAML.replace("robot: ur5e", f"robot: {tmp_path / 'arm.urdf'}"))
    (folder / "p1.yaml").write_text(f"format: kgp-problem/1\nname: p1\nworkspace: cell.yaml\nstart: [{START}]\ngoal: [{GOAL}]\n")
    argv = ["bench", "--problems", folder, "--planners", "none", "--against", "rrt", "--max-time", "0.2",
            "--jobs", "1", "--out", tmp_path / "bench"]
    code, _, err = kgp(capsys, *argv)
    assert code == 0, err
    edited = URDF.read_text().replace('radius="0.045"', 'radius="0.046"', 1)
    assert edited != URDF.read_text()
    (tmp_path / "arm.urdf").write_text(edited)
    code, _, err = kgp(capsys, *argv)
    assert code == 2 and "made with other settings (source" in err, err


# -- 4, 7, 13: robot files no checker could trust ---------------------------------------------------
@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: re.sub(r"<collision>.*?</collision>", "", t, flags=re.S), "no <collision> shapes"),
        (lambda t: re.sub(r'<joint name="[a-z_0-9]+"', '<joint name="j"', t), "joint name 'j' is given twice"),
        (lambda t: t.replace('<link name="wrist_3_link">', '<link name="wrist_2_link">'), "link name 'wrist_2_link' is given twice"),
        (lambda t: t.replace('lower="-3.141592654" upper="3.141592654"', 'lower="-1e5" upper="1e5"'), "[-4 pi, 4 pi]"),
        (lambda t: t.replace('lower="-3.141592654" upper="3.141592654"', 'lower="-1e300" upper="1e300"'), "[-4 pi, 4 pi]"),
        (lambda t: t.replace('lower="-3.141592654" upper="3.141592654"', 'lower="1" upper="-1"', 1), "lower < upper"),
    ],
    ids=["no-collision", "duplicate-joints", "duplicate-links", "limits-1e5", "limits-1e300", "limits-reversed"],
)
def test_4_7_13_a_urdf_no_checker_could_trust_is_refused(tmp_path, capsys, edit, match):
    path = urdf_workspace(tmp_path, edit(URDF.read_text()))
    refused(capsys, "workspace", "check", path, "--samples", "10", "--pairs", "0", match=match)
    refused(capsys, "plan", "-w", path, "--planner", "rrt", "--start", START, "--goal", GOAL, "--time", "0.2",
            match=match)


def test_4_7_13_the_shipped_urdfs_still_load(tmp_path, capsys):
    for name in ("ur5e.urdf", "ur5.urdf"):
        path = urdf_workspace(tmp_path, (URDF.parent / name).read_text(), name=name)
        code, out, err = kgp(capsys, "workspace", "check", path, "--samples", "10", "--pairs", "0")
        assert code == 0 and "cell" in out, err


def test_7_a_moveit_import_for_a_urdf_with_duplicate_joints_is_refused(tmp_path, capsys):
    (tmp_path / "arm.urdf").write_text(re.sub(r'<joint name="[a-z_0-9]+"', '<joint name="j"', URDF.read_text()))
    out = tmp_path / "w.yaml"
    refused(capsys, "workspace", "import", SCENE, "--robot", tmp_path / "arm.urdf", "--base", BASE, "--request", REQUEST,
            "--out", out, "--problem", tmp_path / "p.yaml", match="given twice")
    assert not out.exists()


def test_13_a_2_gb_sparse_urdf_is_refused_unread(tmp_path, capsys):
    path = urdf_workspace(tmp_path, "")
    with open(tmp_path / "arm.urdf", "wb") as handle:
        handle.truncate(2 * 10**9)  # sparse: no disk used
    refused(capsys, "workspace", "check", path, "--samples", "10", "--pairs", "0", match="a robot URDF file holds at most")


# -- 6: training on a killed aggregate's output -------------------------------------------------------
@pytest.fixture(scope="module")
def unfinished_round(tmp_path_factory) -> Path:
    from kgp.dagger.rounds import write_augmented
    from kgp.oracle.dataset import read_dataset

    folder = tmp_path_factory.mktemp("round")
    source = read_dataset(make_dataset(folder, per=4, names=("ws01", "small"), test_every=2))
    path = folder / "round1.h5"
    write_augmented(path, source, np.zeros(len(source), dtype=np.int64), [{"round": 1, "planner": "kg-b", "complete": False}])
    return path


def test_6_train_refuses_an_unfinished_round(unfinished_round, tmp_path, capsys):
    refused(capsys, "train", "--data", unfinished_round, "--out", tmp_path / "run", "--epochs", "1", "--hidden", "8",
            "--layers", "1", match="rerun the same kgp aggregate command")
    assert not (tmp_path / "run").exists()


def test_6_oracle_info_shows_the_round_status(unfinished_round, capsys):
    code, out, err = kgp(capsys, "oracle", "info", unfinished_round)
    assert code == 0, err
    assert "round 1: unfinished" in " ".join(out.split())


# -- 8, 16: outputs only to regular files or new paths --------------------------------------------------
def test_8_force_never_replaces_a_fifo_or_a_folder(tmp_path, capsys):
    pipe = fifo(tmp_path, "pipe.yaml")
    refused(capsys, "workspace", "new", pipe, "--force", match="is a FIFO")
    assert stat.S_ISFIFO(os.stat(pipe).st_mode)
    folder = tmp_path / "adir.json"
    folder.mkdir()
    line = refused(capsys, "plan", "-w", WS01, "--planner", "rrt", "--out", folder, "--force", match="is a directory")
    assert ".tmp" not in line and folder.is_dir() and not list(folder.iterdir())


def test_8_oracle_refuses_a_fifo_as_its_dataset_before_any_work(tmp_path, capsys):
    pipe = fifo(tmp_path, "d.h5")
    refused(capsys, "oracle", "--workspaces", "1", "--per", "1", "--planner", "rrt", "--time", "0.1", "--jobs", "1",
            "--out", pipe, match="is a FIFO")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.h5"]  # not even a lock file beside it


def test_8_the_atomic_writer_refuses_a_fifo_too(tmp_path):
    from kgp.files.atomic import atomic_write_text

    pipe = fifo(tmp_path, "pipe.txt")
    with pytest.raises(OutputError, match="is a FIFO"):
        atomic_write_text(pipe, "text")
    assert stat.S_ISFIFO(os.stat(pipe).st_mode) and sorted(p.name for p in tmp_path.iterdir()) == ["pipe.txt"]


def test_8_dev_null_is_refused_as_an_output_even_with_force():
    """Asked only: nothing is written, so a missing refusal cannot replace the device."""
    from kgp.cli._common import refuse_overwrite

    with pytest.raises(OutputError, match="is a character device"):
        refuse_overwrite(Path("/dev/null"), True, "--out")


def test_16_an_output_under_a_file_is_refused_before_planning_naming_the_users_path(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    line = refused(capsys, "plan", "-w", WS01, "--planner", "rrt", "--out", tmp_path / "p.json",
                   "--trajectory", tmp_path / "afile" / "t.csv", match=str(tmp_path / "afile" / "t.csv"))
    assert ".tmp" not in line and not (tmp_path / "p.json").exists()


def test_16_workspace_import_writes_neither_file_when_the_problem_cannot_be_written(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    refused(capsys, *import_argv(tmp_path, "--request", REQUEST, "--out", tmp_path / "w.yaml", "--problem",
                                 tmp_path / "afile" / "p.yaml"), match="afile")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_16_staged_outputs_are_all_or_nothing(tmp_path):
    from kgp.files.atomic import staged_outputs

    first, second = tmp_path / "a.json", tmp_path / "b.csv"
    first.write_text("old")
    with pytest.raises(RuntimeError):
        with staged_outputs([first, second]) as (a, b):
            assert a.suffix == ".json" and b.suffix == ".csv"  # writers that read the suffix see the format
            a.write_text("new")
            raise RuntimeError("the second writer failed")
    assert first.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
    with staged_outputs([first, second]) as (a, b):
        a.write_text("new")
        b.write_text("csv")
    assert first.read_text() == "new" and second.read_text() == "csv" and len(list(tmp_path.iterdir())) == 2


# -- 9, 10: every pair of outputs compared resolved -------------------------------------------------------
def test_9_import_out_and_problem_are_compared_resolved(tmp_path, capsys):
    out = tmp_path / "out"
    refused(capsys, *import_argv(tmp_path, "--request", REQUEST, "--out", out / "cell.yaml", "--problem",
                                 f"{out}/sub/../cell.yaml"), match="--out and --problem are the same file")
    assert not out.exists()


def test_9_a_hard_link_is_the_same_file(tmp_path, capsys):
    (tmp_path / "a.yaml").write_text("old")
    os.link(tmp_path / "a.yaml", tmp_path / "b.yaml")
    refused(capsys, *import_argv(tmp_path, "--request", REQUEST, "--out", tmp_path / "a.yaml", "--problem",
                                 tmp_path / "b.yaml", "--force"), match="are the same file")
    assert (tmp_path / "a.yaml").read_text() == "old"


@pytest.mark.parametrize("options", [("--out", "--trajectory"), ("--render", "--trajectory"), ("--out", "--render")])
def test_10_plan_refuses_one_file_for_two_outputs(tmp_path, capsys, options):
    target = tmp_path / "x.csv"
    refused(capsys, "plan", "-w", WS01, "--planner", "rrt", options[0], target, options[1], tmp_path / "." / "x.csv",
            match=f"{options[0]} and {options[1]} are the same file")
    assert not target.exists()


def test_10_simulate_refuses_one_file_for_two_outputs(tmp_path, capsys):
    workspace = SHIPPED / "dynamic" / "ws01-worker.yaml"
    refused(capsys, "simulate", "-w", workspace, "--out", tmp_path / "e.json", "--render", tmp_path / "e.json",
            match="--out and --render are the same file")


# -- 12: FIFOs, devices and folders are refused unread, whatever reads them ------------------------------
@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_12_workspace_check_and_import_refuse_what_is_not_a_regular_file(tmp_path, capsys, kind):
    path = {"fifo": lambda: fifo(tmp_path, "w.yaml"), "device": lambda: Path("/dev/zero"),
            "folder": lambda: Path(tmp_path)}[kind]()
    match = {"fifo": "a FIFO", "device": "a character device", "folder": "a directory"}[kind]
    refused(capsys, "workspace", "check", path, match=match)
    refused(capsys, "workspace", "import", path, "--robot", "ur5", "--base", BASE, "--out", tmp_path / "o.yaml", match=match)
    refused(capsys, *import_argv(tmp_path, "--request", path, "--out", tmp_path / "o.yaml", "--problem",
                                 tmp_path / "p.yaml"), match=match)
    assert not (tmp_path / "o.yaml").exists()


@pytest.mark.parametrize("where", ["/dev/zero", "fifo"])
def test_12_a_problem_whose_workspace_is_not_a_regular_file_is_refused(tmp_path, capsys, where):
    target = "/dev/zero" if where == "/dev/zero" else str(fifo(tmp_path, "w.yaml"))
    problem = tmp_path / "p.yaml"
    problem.write_text(f"format: kgp-problem/1\nname: p\nworkspace: {target}\nstart: [{START}]\ngoal: [{GOAL}]\n")
    refused(capsys, "plan", "--problem", problem, match="not a workspace file")
    refused(capsys, "plan", "--problem", fifo(tmp_path, "pp.yaml"), match="a FIFO")


def test_12_datasets_checkpoints_motions_and_paths_refuse_a_fifo(tmp_path, capsys):
    refused(capsys, "oracle", "info", fifo(tmp_path, "d.h5"), match="a FIFO")
    refused(capsys, "train", "--data", fifo(tmp_path, "t.h5"), "--out", tmp_path / "run", "--epochs", "1", match="a FIFO")
    refused(capsys, "plan", "-w", WS01, "--model", fifo(tmp_path, "m.pt"), match="a FIFO")
    from kgp.human import read_motion_csv
    from kgp.planner.pathfile import read_path

    with pytest.raises(MotionError, match="a FIFO"):
        read_motion_csv(fifo(tmp_path, "m.csv"))
    with pytest.raises(FormatError, match="a character device"):
        read_path("/dev/zero")


def test_12_a_fifo_in_place_of_the_bench_journal_is_refused(tmp_path, capsys):
    (tmp_path / "bench").mkdir()
    fifo(tmp_path / "bench", "runs.jsonl")
    code, _, err = kgp(capsys, "bench", "-w", WS01, "--per", "1", "--planners", "none", "--against", "rrt",
                       "--max-time", "0.2", "--jobs", "1", "--out", tmp_path / "bench")
    lines = err.strip().splitlines()  # bench's transient progress bar leaves an empty line before it
    assert code == 2 and len(lines) == 1 and "runs.jsonl: a FIFO" in lines[0], err


def test_12_human_new_writes_no_motion_it_could_not_read_back(tmp_path, capsys):
    refused(capsys, "human", "new", "-w", WS01, "--out", tmp_path / "m.csv", "--duration", "86400", match="at most 1000000")
    assert not (tmp_path / "m.csv").exists()


def test_12_the_reader_reads_at_most_cap_plus_one_bytes(tmp_path):
    from kgp.files.reading import read_bounded

    path = tmp_path / "f"
    path.write_bytes(b"x" * 100)
    assert read_bounded(path, 100, "test") == b"x" * 100
    with pytest.raises(Exception, match="a test file holds at most 99"):
        read_bounded(path, 99, "test")


# -- 17, 18, 19: MoveIt imports ----------------------------------------------------------------------------
def scene_with(tmp_path: Path, change) -> Path:
    data = yaml.safe_load(SCENE.read_text())
    change(data)
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_17_a_lower_case_add_is_checked_for_duplicate_ids(tmp_path, capsys):
    def twice(data):
        objects = data["world"]["collision_objects"]
        objects.append(json.loads(json.dumps(objects[0])))
        objects[-1]["operation"] = "add"

    path = scene_with(tmp_path, twice)
    refused(capsys, "workspace", "import", path, "--robot", "ur5", "--base", BASE, "--out", tmp_path / "w.yaml",
            match="is given twice")


@pytest.mark.parametrize("octomap", ["a string", [1, 2, 3], {"octomap": "x"}, {"octomap": {"data": "abc"}}])
def test_18_a_malformed_octomap_is_refused(tmp_path, capsys, octomap):
    path = scene_with(tmp_path, lambda data: data["world"].update(octomap=octomap))
    refused(capsys, "workspace", "import", path, "--robot", "ur5", "--base", BASE, "--out", tmp_path / "w.yaml",
            match="world.octomap")


def test_19_a_bad_name_is_blamed_on_the_name_option(tmp_path, capsys):
    line = refused(capsys, *import_argv(tmp_path, "--out", tmp_path / "w.yaml", "--name", "../x"), match="--name")
    assert str(SCENE) not in line


@pytest.mark.parametrize("which", ["start", "goal"])
def test_19_an_out_of_limits_request_names_the_request_file(tmp_path, capsys, which):
    data = yaml.safe_load(REQUEST.read_text())
    if which == "start":
        data["start_state"]["joint_state"]["position"][0] = 4.0
    else:
        data["goal_constraints"][0]["joint_constraints"][0]["position"] = 4.0
    request = tmp_path / "request.yaml"
    request.write_text(yaml.safe_dump(data))
    refused(capsys, *import_argv(tmp_path, "--request", request, "--out", tmp_path / "w.yaml", "--problem", tmp_path / "p.yaml"),
            match=f"{request}: ")
    assert not (tmp_path / "w.yaml").exists()
