"""Issue 23: ``kgp trajectory`` as hard to fool as the older commands.

A path's columns are the robot's joints (never reshaped); the path is re-checked in the
workspace it names (``-w`` overrides, ``--unchecked`` is the only way to skip, and the
files then say so); ``--jerk`` holds on every segment; the sample count has a cap,
checked before anything is allocated; a malformed path file or an option that cannot
be timed is one line and exit 2. Also a pose whose numbers are absurd (``--goal-pose``).
"""

from __future__ import annotations

import json
import shutil
import warnings

import numpy as np
import pytest
from planned import WS01, planned_paths

from kgp.cli import _run
from kgp.collision import CollisionChecker
from kgp.contract.result import PlanResult
from kgp.errors import TrajectoryError
from kgp.planner.pathfile import write_path
from kgp.trajectory import Limits, time_parameterise
from kgp.trajectory.export import read_trajectory_csv
from kgp.world.workspace import load_workspace

START = [-1.0, -1.2, 1.0, -1.4, -1.57, 0.0]


def path_file(tmp_path, waypoints, name="path.json", **changes):
    """A solved ``kgp-path/1`` document holding ``waypoints`` as given (any shape), planned in ws01."""
    waypoints = np.asarray(waypoints, dtype=float)
    result = PlanResult("rrtconnect", "solved", np.zeros((0, 6)), 0.01)
    document_path = tmp_path / name
    write_path(document_path, result, "ws01", START, START)
    document = json.loads(document_path.read_text())
    document["success"], document["status"] = True, "solved"
    document["waypoints"] = waypoints.tolist()
    document.pop("workspace_file", None)  # the shipped ws01, found by its name
    document.update(changes)
    document_path.write_text(json.dumps(document))
    return document_path


def refused(capsys, argv, needle=""):
    """``argv`` ends in exit 2 and one line naming ``needle``; return that line."""
    capsys.readouterr()
    code = _run(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("kgp: error: "), (argv[:4], code, err)
    assert needle in err, (needle, err)
    return err


def through_a_box() -> np.ndarray:
    """A straight start -> goal in ws01 whose ends are free and whose segment is not."""
    rng = np.random.default_rng(4)
    with CollisionChecker(load_workspace(WS01)) as checker:
        while True:
            ends = checker.robot.sample(rng, 2)
            if checker.is_valid(ends[0]) and checker.is_valid(ends[1]) and checker.first_invalid_segment(ends) is not None:
                return ends


# -- defect 1: columns are the robot's joints -----------------------------------------------------
@pytest.mark.parametrize("shape, needle", [((6, 7), "have 7 joint values each; the ur5e has 6 joints"),
                                           ((2, 12), "have 12 joint values each"), ((3, 5), "have 5"),
                                           ((4, 6, 1), "joint values are numbers")])
def test_a_path_whose_rows_are_not_the_robots_joints_is_refused(tmp_path, capsys, shape, needle):
    waypoints = np.full(shape, 0.1)
    source = path_file(tmp_path, waypoints)
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv"), "--unchecked"], needle)
    assert not (tmp_path / "t.csv").exists()


# -- defect 2: checked by default, in the workspace the path names ----------------------------------
def test_without_w_the_path_is_checked_in_the_workspace_it_names(tmp_path, capsys):
    source = path_file(tmp_path, through_a_box())
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv")], "in collision in ws01")
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("joint", [10.0, 4.0, -3.2])
def test_joint_limits_are_checked_even_unchecked(tmp_path, capsys, joint):
    path = planned_paths()[0].copy()
    path[1, 2] = joint
    source = path_file(tmp_path, path)
    for extra in ([], ["--unchecked"]):
        refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv"), *extra], "joint limits")
    assert not (tmp_path / "t.csv").exists()


def test_a_workspace_that_cannot_be_found_is_refused_naming_w(tmp_path, capsys):
    source = path_file(tmp_path, planned_paths()[0], workspace="nowhere")
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv")], "-w")
    source = path_file(tmp_path, planned_paths()[0], name="gone.json", workspace_file="missing/cell.yaml")
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv")], "-w")
    (tmp_path / "folder").mkdir()
    for where, needle in (("folder", "a directory"), ("/dev/zero", "a character device")):
        source = path_file(tmp_path, planned_paths()[0], name="odd.json", workspace_file=where)
        refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv")], needle)
    assert not (tmp_path / "t.csv").exists()


def test_plan_records_its_workspace_file_and_trajectory_finds_it(tmp_path, capsys):
    cell = tmp_path / "cells" / "ws01.yaml"
    cell.parent.mkdir()
    shutil.copy(WS01, cell)
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "p.json"
    assert _run(["plan", "-w", str(cell), "--planner", "rrtconnect", "--seed", "3", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["workspace_file"] == "../cells/ws01.yaml"
    # found through the file it names, not the shipped ws01: an obstacle added there is seen
    assert _run(["trajectory", str(out), "--out", str(tmp_path / "t.script")]) == 0
    text = (tmp_path / "t.script").read_text()
    assert "collision-checked in workspace 'ws01'" in text and "NOT" not in text
    document = json.loads(out.read_text())
    with CollisionChecker(load_workspace(cell)) as checker:
        assert checker.is_path_valid(np.asarray(document["waypoints"]))
    mid = np.mean(document["waypoints"][:2], axis=0)
    from kgp.robot import UR5E

    elbow = UR5E.joint_positions(mid)[2]
    blocker = f"\n- {{name: blocker, center: [{elbow[0]:.3f}, {elbow[1]:.3f}, {elbow[2]:.3f}], size: [0.2, 0.2, 0.2]}}\n"
    cell.write_text(cell.read_text().rstrip("\n") + blocker)
    load_workspace(cell)
    refused(capsys, ["trajectory", str(out), "--out", str(tmp_path / "u.csv")], "in collision in ws01")


def test_unchecked_files_say_so_and_checked_ones_say_where(tmp_path, capsys):
    source = path_file(tmp_path, through_a_box())
    for suffix in ("csv", "json", "script"):
        assert _run(["trajectory", str(source), "--out", str(tmp_path / f"t.{suffix}"), "--unchecked"]) == 0
    csv = (tmp_path / "t.csv").read_text()
    assert csv.startswith("# kgp: NOT collision-checked")
    assert len(read_trajectory_csv(tmp_path / "t.csv")) > 1
    document = json.loads((tmp_path / "t.json").read_text())
    assert document["kgp"]["checked"] == {"joint_limits": "ur5e", "collisions": None}
    script = (tmp_path / "t.script").read_text()
    assert "NOT collision-checked" in script and "lies on the collision-checked path" not in script
    good = path_file(tmp_path, planned_paths()[0], name="good.json")
    for suffix in ("csv", "json", "script"):
        assert _run(["trajectory", str(good), "--out", str(tmp_path / f"g.{suffix}")]) == 0
    assert (tmp_path / "g.csv").read_text().startswith("t,q1")
    assert json.loads((tmp_path / "g.json").read_text())["kgp"]["checked"] == {"joint_limits": "ur5e", "collisions": "ws01"}
    assert "collision-checked in workspace 'ws01'" in (tmp_path / "g.script").read_text()


# -- defect 5: the jerk limit on every segment, short ones included ------------------------------
def sampled_jerk(trajectory) -> float:
    return float(np.abs(np.diff(trajectory.accelerations, axis=0)).max() * trajectory.rate_hz)


@pytest.mark.parametrize("jerk", [100.0, 1000.0, 1e5])
def test_the_jerk_limit_holds_on_short_segments(jerk):
    a = np.linspace(-1.0, 1.0, 6)
    path = np.stack([a, a + 3e-6, a + 1e-5, a + 1e-5 - 2e-6, a + 1e-7, a + 0.2, a + 0.2 + 4e-6, a])
    limits = Limits.ur5e(jerk=jerk)
    trajectory = time_parameterise(path, limits, 500.0)
    assert sampled_jerk(trajectory) <= jerk * (1 + 1e-6)
    assert np.array_equal(trajectory.positions[-1], path[-1]) and not trajectory.velocities[-1].any()


def test_the_verification_refuses_a_jerk_over_the_limit():
    from kgp.trajectory.timing import Trajectory, _verify

    limits = Limits.ur5e(jerk=100.0)
    q = np.zeros((3, 6))
    q[1, 0], q[2, 0] = 1e-6, 2e-6
    acceleration = np.zeros((3, 6))
    acceleration[1, 0] = 1.0  # 1 rad/s^2 within one 2 ms step: 500 rad/s^3
    trajectory = Trajectory(np.arange(3) / 500.0, q, np.zeros((3, 6)), acceleration, q[[0, 2]], np.array([0, 2]), limits, 500.0, 0.0)
    with pytest.raises(Exception, match="jerk"):
        _verify(trajectory)


# -- defect 11: a cap on samples, checked first ----------------------------------------------------
def zigzag(count: int) -> np.ndarray:
    a = np.array(START)
    return np.stack([a + (0.5 if i % 2 else 0.0) for i in range(count)])


def test_a_trajectory_over_the_sample_cap_is_refused_before_it_is_built(tmp_path, capsys):
    from kgp.trajectory.timing import MAX_SAMPLES

    source = path_file(tmp_path, zigzag(400))
    err = refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv"), "--rate", "10000", "--unchecked"],
                  f"{MAX_SAMPLES:,}")
    assert "--rate" in err
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv"), "--velocity-scale", "0.01", "--unchecked"],
            "--velocity-scale")
    with pytest.raises(TrajectoryError, match="samples"):
        time_parameterise(zigzag(400), Limits.ur5e(jerk=1e-3))
    assert not (tmp_path / "t.csv").exists()


# -- defect 14: malformed path files and options that cannot be timed: one line, exit 2 ------------
def damaged(tmp_path, name: str, text: str):
    target = tmp_path / name
    target.write_text(text)
    return target


@pytest.mark.parametrize("change", [
    {"waypoints": None}, {"waypoints": {"a": 1}}, {"waypoints": 7}, {"waypoints": "abc"}, {"waypoints": [[0.0] * 6, [0.0] * 5]},
    {"waypoints": [[0.0] * 6, ["x"] * 6]}, {"waypoints": [[0.0] * 6, [None] * 6]}, {"waypoints": [[0.0] * 6, [True] * 6]},
    {"waypoints": [0.0] * 6}, {"waypoints": [[[0.0] * 6]]}, {"waypoints": [[1e400] * 6]}, {"success": "yes"},
    {"status": ["solved"]}, {"workspace": 7}, {"workspace_file": 7},
])
def test_a_malformed_path_document_is_one_line(tmp_path, capsys, change):
    source = path_file(tmp_path, planned_paths()[0])
    document = json.loads(source.read_text())
    if change.get("waypoints", 0) is None:
        del document["waypoints"]
    else:
        document.update(change)
    source.write_text(json.dumps(document).replace("Infinity", "1e400"))
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv")], str(source))


@pytest.mark.parametrize("text", ["[" * 100_000 + "]" * 100_000, '{"format": "kgp-path/1", "waypoints": ' + "[" * 50_000 + "]" * 50_000 + "}",
                                  "", "\x00\x01", '{"format": "kgp-path/1"' + ', "a": 1' * 10 + "}"])
def test_a_path_file_that_is_no_document_is_one_line(tmp_path, capsys, text):
    refused(capsys, ["trajectory", str(damaged(tmp_path, "p.json", text)), "--out", str(tmp_path / "t.csv")], "p.json")


def test_too_many_waypoints_or_bytes_are_refused_before_timing(tmp_path, capsys):
    from kgp.files.reading import MAX_PATH_JSON_BYTES
    from kgp.planner.pathfile import MAX_WAYPOINTS

    source = path_file(tmp_path, zigzag(MAX_WAYPOINTS + 1))
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv")], f"at most {MAX_WAYPOINTS:,}")
    big = damaged(tmp_path, "big.json", '{"format": "kgp-path/1", "waypoints": []}' + " " * MAX_PATH_JSON_BYTES)
    refused(capsys, ["trajectory", str(big), "--out", str(tmp_path / "t.csv")], "at most")


def test_the_path_file_is_never_its_own_output(tmp_path, capsys):
    source = path_file(tmp_path, planned_paths()[0])
    before = source.read_bytes()
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "." / source.name), "--format", "json", "--force"],
            "the path file itself")
    assert source.read_bytes() == before


@pytest.mark.parametrize("option", [["--acceleration-scale", "1e-9"], ["--velocity-scale", "1e-300"], ["--jerk", "1e-300"],
                                    ["--jerk", "1e-9"], ["--acceleration-scale", "1e-300", "--jerk", "1e300"],
                                    ["--velocity-scale", "5e-324"]])
def test_options_that_cannot_be_timed_are_one_line(tmp_path, capsys, option):
    source = path_file(tmp_path, planned_paths()[0])
    refused(capsys, ["trajectory", str(source), "--out", str(tmp_path / "t.csv"), *option], "samples")
    assert not (tmp_path / "t.csv").exists()


def test_a_jerk_limit_too_high_to_bind_is_no_limit(tmp_path):
    source = path_file(tmp_path, planned_paths()[0])
    assert _run(["trajectory", str(source), "--out", str(tmp_path / "t.csv"), "--jerk", "1e300"]) == 0
    free = time_parameterise(planned_paths()[0], Limits.ur5e())
    assert len(read_trajectory_csv(tmp_path / "t.csv")) == len(free)


# -- defect 15: pose components ------------------------------------------------------------------------
@pytest.mark.parametrize("pose", ["0.4,0.3,0.4,1e300,0,0", "0.4,0.3,0.4,0,0,-1e20", "1e300,0,0.4,0,0,0", "0.4,0.3,0.4,7,0,0",
                                  "0.4,-1e200,0.4,3.14,0,0"])
def test_an_absurd_pose_is_one_line_and_no_warning(capsys, pose):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        refused(capsys, ["plan", "-w", str(WS01), "--planner", "rrtconnect", "--start", ",".join(map(str, START)),
                         "--goal-pose", pose], "--goal-pose")
