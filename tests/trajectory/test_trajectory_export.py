"""Trajectory files: CSV, ROS JointTrajectory JSON, URScript; written by ``kgp trajectory``,
``kgp plan --trajectory`` and ``kgp demo``."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from planned import WS01, planned_paths

from kgp.cli import _run
from kgp.collision import CollisionChecker
from kgp.contract.result import PlanResult
from kgp.errors import TrajectoryError
from kgp.files.formats import TRAJECTORY_COLUMNS, TRAJECTORY_FORMAT
from kgp.planner.pathfile import read_path, write_path
from kgp.robot import JOINT_NAMES, UR5E
from kgp.trajectory import Checked, Limits, time_parameterise, write_trajectory
from kgp.trajectory.export import read_trajectory_csv, urscript_text
from kgp.world.workspace import load_workspace

NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
JOINT_TRAJECTORY_POINT = {"positions", "velocities", "accelerations", "effort", "time_from_start"}


def write_path_file(path, waypoints, status="solved") -> None:
    result = PlanResult("rrtconnect", status, waypoints if status == "solved" else np.zeros((0, 6)), 0.01)
    write_path(path, result, "ws01", waypoints[0], waypoints[-1])


def check_samples(t, q, dq, ddq, waypoints, limits: Limits) -> None:
    from kgp.trajectory import distance_to_polyline

    assert np.array_equal(q[0], waypoints[0]) and np.array_equal(q[-1], waypoints[-1])
    assert not dq[0].any() and not dq[-1].any()
    assert np.all(np.diff(t) > 0)
    assert np.all(np.abs(dq) <= limits.velocity_array + 1e-6)
    assert np.all(np.abs(ddq) <= limits.acceleration_array + 1e-6)
    assert distance_to_polyline(q, waypoints).max() <= 1e-9


def test_csv_round_trips_every_number(tmp_path):
    path = planned_paths()[0]
    trajectory = time_parameterise(path, Limits.ur5e())
    write_trajectory(tmp_path / "t.csv", trajectory, checked=Checked("ur5e", "ws01"))  # planned and validated in ws01
    header = (tmp_path / "t.csv").read_text().splitlines()[0]
    assert header == "t," + ",".join(f"q{i}" for i in range(1, 7)) + "," + ",".join(f"dq{i}" for i in range(1, 7)) \
        + "," + ",".join(f"ddq{i}" for i in range(1, 7))
    assert tuple(header.split(",")) == TRAJECTORY_COLUMNS
    table = read_trajectory_csv(tmp_path / "t.csv")
    assert np.array_equal(table[:, 0], trajectory.times)
    assert np.array_equal(table[:, 1:7], trajectory.positions)
    assert np.array_equal(table[:, 7:13], trajectory.velocities)
    assert np.array_equal(table[:, 13:], trajectory.accelerations)
    check_samples(table[:, 0], table[:, 1:7], table[:, 7:13], table[:, 13:], path, trajectory.limits)


def test_json_has_the_joint_trajectory_layout(tmp_path):
    path = planned_paths()[1]
    trajectory = time_parameterise(path, Limits.ur5e(0.5, 0.5), 250.0)
    write_trajectory(tmp_path / "t.json", trajectory, source={"path": "p.json"})
    document = json.loads((tmp_path / "t.json").read_text())
    assert document["format"] == TRAJECTORY_FORMAT
    assert set(document) == {"format", "header", "joint_names", "points", "kgp"}
    assert document["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "base_link"}
    assert document["joint_names"] == list(JOINT_NAMES)
    assert JOINT_NAMES[0] == "shoulder_pan_joint" and JOINT_NAMES[-1] == "wrist_3_joint"
    points = document["points"]
    assert len(points) == len(trajectory)
    for point in points:
        assert set(point) == JOINT_TRAJECTORY_POINT
        assert all(len(point[key]) == 6 for key in ("positions", "velocities", "accelerations"))
        stamp = point["time_from_start"]
        assert set(stamp) == {"sec", "nanosec"} and isinstance(stamp["sec"], int) and 0 <= stamp["nanosec"] < 10**9
    t = np.array([p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points])
    assert np.allclose(t, trajectory.times, atol=1e-9)
    q, dq, ddq = (np.array([p[key] for p in points]) for key in ("positions", "velocities", "accelerations"))
    check_samples(t, q, dq, ddq, path, trajectory.limits)
    assert document["kgp"]["limits"]["velocity_scale"] == 0.5 and document["kgp"]["source"] == {"path": "p.json"}


def urscript_blocks(text: str) -> list[str]:
    """The program's lines, checking that every block opened (def, while, if) is closed by an end."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    depth = 0
    for line in lines:
        if line.startswith("#"):
            continue
        if re.match(r"^(def|while|if)\b.*:$", line):
            depth += 1
        elif line == "end":
            depth -= 1
            assert depth >= 0, "an end without a block"
    assert depth == 0, "a block left open"
    return lines


def test_urscript_is_one_program_with_one_servoj_per_sample():
    path = planned_paths()[2]
    trajectory = time_parameterise(path, Limits.ur5e())
    text = urscript_text(trajectory)
    lines = urscript_blocks(text)
    assert lines[0] == "def kgp_trajectory():" and lines[-1] == "end"
    servo = [line for line in lines if line.startswith("servoj(")]
    assert len(servo) == len(trajectory) == text.count("servoj(")
    targets = []
    for line in servo:
        match = re.fullmatch(r"servoj\(\[([^\]]*)\], t=([0-9.]+), lookahead_time=([0-9.]+), gain=(\d+)\)", line)
        assert match, line
        numbers = [float(x) for x in match.group(1).split(",")]
        assert len(numbers) == 6 and all(math.isfinite(x) for x in numbers)
        assert float(match.group(2)) == 0.002  # one e-Series control period per sample at 500 Hz
        assert 0.03 <= float(match.group(3)) <= 0.2 and 100 <= int(match.group(4)) <= 2000  # URScript's ranges
        targets.append(numbers)
    assert np.abs(np.array(targets) - trajectory.positions).max() <= 1e-12
    # every number in the program is finite, and the start check uses the first sample
    assert all(math.isfinite(float(x)) for x in NUMBER.findall(text))
    assert "get_actual_joint_positions()" in text and "halt" in text


def test_urscript_refuses_a_rate_off_the_control_period():
    trajectory = time_parameterise(planned_paths()[0], Limits.ur5e(), rate_hz=300.0)
    with pytest.raises(TrajectoryError, match="control period"):
        urscript_text(trajectory)
    assert urscript_text(time_parameterise(planned_paths()[0], Limits.ur5e(), rate_hz=125.0)).count("t=0.008000") == \
        len(time_parameterise(planned_paths()[0], Limits.ur5e(), rate_hz=125.0))


def test_cli_writes_all_three_formats_and_refuses_bad_input(tmp_path, capsys):
    path = planned_paths()[3]
    source = tmp_path / "path.json"
    write_path_file(source, path)
    for suffix in ("csv", "json", "script"):
        out = tmp_path / f"t.{suffix}"
        assert _run(["trajectory", str(source), "--out", str(out), "-w", str(WS01)]) == 0
        assert out.stat().st_size > 0
    table = read_trajectory_csv(tmp_path / "t.csv")
    check_samples(table[:, 0], table[:, 1:7], table[:, 7:13], table[:, 13:], read_path(source)["waypoints"], Limits.ur5e())
    capsys.readouterr()
    # an existing file is kept without --force
    before = (tmp_path / "t.csv").read_bytes()
    assert _run(["trajectory", str(source), "--out", str(tmp_path / "t.csv"), "--velocity-scale", "0.5"]) == 2
    assert (tmp_path / "t.csv").read_bytes() == before
    assert _run(["trajectory", str(source), "--out", str(tmp_path / "t.csv"), "--velocity-scale", "0.5", "--force"]) == 0
    slow = read_trajectory_csv(tmp_path / "t.csv")
    assert np.abs(slow[:, 7:13]).max() <= np.pi / 2 + 1e-6 and slow[-1, 0] > table[-1, 0]
    capsys.readouterr()
    failed = tmp_path / "failed.json"
    write_path_file(failed, path, status="failed")
    bent = tmp_path / "bent.json"
    document = json.loads(source.read_text())
    with CollisionChecker(load_workspace(WS01)) as checker:
        samples = UR5E.sample(np.random.default_rng(3), 100)
        blocked = samples[~checker.is_valid_batch(samples)][0]
    document["waypoints"].insert(1, blocked.tolist())  # a waypoint in collision
    bent.write_text(json.dumps(document))
    for args, needle in (
        ([str(failed), "--out", str(tmp_path / "x.csv")], "not solved"),
        ([str(source), "--out", str(tmp_path / "x.txt")], "suffix"),
        ([str(source), "--out", str(tmp_path / "x.csv"), "--format", "yaml"], "unknown trajectory format"),
        ([str(source), "--out", str(tmp_path / "x.csv"), "--acceleration-scale", "0"], "--acceleration-scale"),
        ([str(source), "--out", str(tmp_path / "x.script"), "--rate", "300"], "control period"),
        ([str(bent), "--out", str(tmp_path / "x.csv"), "-w", str(WS01)], "segment 0-1 is in collision in ws01"),
        ([str(tmp_path / "none.json"), "--out", str(tmp_path / "x.csv")], "no such path file"),
    ):
        assert _run(["trajectory", *args]) == 2, args
        err = capsys.readouterr().err.strip()
        assert needle in err and len(err.splitlines()) == 1, (args, err)
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "x.script").exists()


def test_plan_writes_the_trajectory_of_its_path(tmp_path, capsys):
    out, timed = tmp_path / "path.json", tmp_path / "motion.json"
    args = ["plan", "-w", str(WS01), "--planner", "rrtconnect", "--seed", "2", "--out", str(out), "--trajectory", str(timed)]
    assert _run(args) == 0, capsys.readouterr().err
    path = read_path(out)["waypoints"]
    points = json.loads(timed.read_text())["points"]
    t = np.array([p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points])
    q, dq, ddq = (np.array([p[key] for p in points]) for key in ("positions", "velocities", "accelerations"))
    check_samples(t, q, dq, ddq, path, Limits.ur5e())
    capsys.readouterr()
    assert _run(args[:-2] + ["--trajectory", str(tmp_path / "m.bin"), "--force"]) == 2
    assert "suffix" in capsys.readouterr().err
    assert _run(args[:-2] + ["--trajectory", str(tmp_path / "m.bin"), "--trajectory-format", "csv", "--force"]) == 0
    assert read_trajectory_csv(tmp_path / "m.bin")[-1, 1:7].tolist() == path[-1].tolist()
