"""Trajectory files: CSV, ROS JointTrajectory-shaped JSON, and a URScript program.

Formats are described in docs/formats.md; tags and columns live in kgp.files.formats.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kgp.errors import TrajectoryError, shown
from kgp.files.atomic import atomic_write_text
from kgp.files.formats import TRAJECTORY_COLUMNS, TRAJECTORY_FORMAT, TRAJECTORY_SUFFIXES
from kgp.robot import JOINT_NAMES, LINK_NAMES
from kgp.trajectory.timing import Trajectory

FORMATS = ("csv", "json", "urscript")

#: UR e-Series control period [s] (500 Hz); servoj is streamed one sample per period.
UR_CONTROL_PERIOD_S = 0.002
#: servoj look-ahead [s]: the minimum (0.03, range 0.03-0.2). The stream is already within
#: the limits, so little smoothing is wanted: more look-ahead lags and rounds the checked
#: samples. 0.03 s with gain 2000 are the UR ROS 2 driver's defaults for the same job.
SERVOJ_LOOKAHEAD_S = 0.03
#: servoj proportional gain (range 100-2000): the highest, for the tightest tracking.
SERVOJ_GAIN = 2000
#: At the start the program halts unless every joint is this close to the trajectory's
#: first sample [rad]: servoj to a far target would jump, off the checked path.
URSCRIPT_START_TOLERANCE = 0.01


@dataclass(frozen=True)
class Checked:
    """What the path was checked against before it was timed; the files say it.

    Attributes:
        robot: the robot whose joint limits every waypoint keeps (its name), or None.
        workspace: the workspace every segment was collision-checked in (its name), or None:
            not collision-checked (``kgp trajectory --unchecked``); the files then say so.
    """

    robot: str | None = None
    workspace: str | None = None

    def to_dict(self) -> dict:
        return {"joint_limits": self.robot, "collisions": self.workspace}

    def sentence(self) -> str:
        """One line for a file's header."""
        if self.workspace is not None:
            return f"every sample lies on the path collision-checked in workspace {self.workspace!r}"
        limits = f"; its waypoints keep the joint limits of {shown(self.robot)}" if self.robot else ""
        return f"NOT collision-checked: the path was timed without a collision check (kgp trajectory --unchecked){limits}"


def format_for(path: str | os.PathLike, given: str | None = None) -> str:
    """The format to write: ``given`` if set, else from the file's suffix."""
    if given is not None:
        if given not in FORMATS:
            raise TrajectoryError(f"unknown trajectory format {given!r}; allowed: {', '.join(FORMATS)}")
        return given
    suffix = Path(path).suffix.lower()
    if suffix not in TRAJECTORY_SUFFIXES:
        allowed = ", ".join(sorted(TRAJECTORY_SUFFIXES))
        raise TrajectoryError(f"{path}: cannot tell the trajectory format from the suffix (allowed {allowed}); name the format: csv, json or urscript")
    return TRAJECTORY_SUFFIXES[suffix]


def csv_text(trajectory: Trajectory, checked: Checked = Checked()) -> str:
    """The CSV: header :data:`kgp.files.formats.TRAJECTORY_COLUMNS`, one row per sample, SI units; a path
    that was not collision-checked gets one comment line before the header that says so."""
    table = np.column_stack([trajectory.times, trajectory.positions, trajectory.velocities, trajectory.accelerations])
    lines = [] if checked.workspace is not None else [f"# kgp: {checked.sentence()}"]
    lines.append(",".join(TRAJECTORY_COLUMNS))
    lines.extend(",".join(repr(float(x)) for x in row) for row in table)
    return "\n".join(lines) + "\n"


def _duration(seconds: float) -> dict:
    """builtin_interfaces/Duration of ``seconds`` (rounded to the nanosecond)."""
    sec, nanosec = divmod(int(round(seconds * 1e9)), 1_000_000_000)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def json_document(trajectory: Trajectory, source: dict | None = None, checked: Checked = Checked()) -> dict:
    """The fields of trajectory_msgs/JointTrajectory, plus kgp's ``format`` tag and a ``kgp`` block.

    ``source`` (optional) is recorded under ``kgp.source`` (e.g. the path file and planner),
    ``checked`` under ``kgp.checked``.
    """
    points = [
        {
            "positions": p.tolist(),
            "velocities": v.tolist(),
            "accelerations": a.tolist(),
            "effort": [],
            "time_from_start": _duration(t),
        }
        for t, p, v, a in zip(trajectory.times, trajectory.positions, trajectory.velocities, trajectory.accelerations)
    ]
    return {
        "format": TRAJECTORY_FORMAT,
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": LINK_NAMES[0]},
        "joint_names": list(JOINT_NAMES),
        "points": points,
        "kgp": {
            "rate_hz": trajectory.rate_hz,
            "duration_s": trajectory.duration_s,
            "optimal_duration_s": trajectory.optimal_duration_s,
            "limits": trajectory.limits.to_dict(),
            "waypoint_samples": trajectory.waypoint_samples.tolist(),
            "source": source or {},
            "checked": checked.to_dict(),
        },
    }


def _list(values: np.ndarray) -> str:
    return "[" + ", ".join(f"{float(x):.12f}" for x in values) + "]"


def urscript_text(trajectory: Trajectory, name: str = "kgp_trajectory", checked: Checked = Checked()) -> str:
    """A URScript program that streams the samples with ``servoj``, one per sample.

    Why servoj and not movej. ``servoj`` plays the stream at our timing, so the robot
    goes through exactly the samples kgp timed and checked. ``movej`` per waypoint (zero
    blend) would let the controller re-time every segment with its own profile.

    The sample period must be a whole number of control periods (rate 500, 250, 100 ...
    Hz), each ``servoj`` blocking for ``t`` = one sample period.
    """
    period = 1.0 / trajectory.rate_hz
    cycles = period / UR_CONTROL_PERIOD_S
    if cycles < 1.0 - 1e-9 or abs(cycles - round(cycles)) > 1e-6:
        raise TrajectoryError(
            f"a URScript stream needs a sample period that is a multiple of the UR control period "
            f"({UR_CONTROL_PERIOD_S} s): --rate 500, 250, 100 ... Hz, got {trajectory.rate_hz:g} Hz"
        )
    if not name.isidentifier():
        raise TrajectoryError(f"URScript program name must be an identifier, got {name!r}")
    servo = f"t={period:.6f}, lookahead_time={SERVOJ_LOOKAHEAD_S}, gain={SERVOJ_GAIN}"
    lines = [
        f"def {name}():",
        f"  # kgp: {len(trajectory)} samples at {trajectory.rate_hz:g} Hz, {trajectory.duration_s:.3f} s;",
        f"  # {checked.sentence()}.",
        f"  textmsg(\"kgp: {len(trajectory)} samples, {trajectory.duration_s:.3f} s\")",
        f"  kgp_start = {_list(trajectory.positions[0])}",
        "  kgp_actual = get_actual_joint_positions()",
        "  kgp_joint = 0",
        "  while kgp_joint < 6:",
        f"    if norm(kgp_actual[kgp_joint] - kgp_start[kgp_joint]) > {URSCRIPT_START_TOLERANCE}:",
        "      popup(\"kgp: the robot is not at the trajectory's start\", \"kgp\", False, True, True)",
        "      halt",
        "    end",
        "    kgp_joint = kgp_joint + 1",
        "  end",
    ]
    if checked.workspace is None:
        lines.insert(3, "  textmsg(\"kgp: NOT collision-checked (kgp trajectory --unchecked)\")")
    lines.extend(f"  servoj({_list(q)}, {servo})" for q in trajectory.positions)
    # A lone ``def ... end`` block is what the controller runs when sent to its
    # primary/secondary interface (or loaded as a script file): no call after it.
    lines += ["  stopj(5.0)", "end", ""]
    return "\n".join(lines)


def write_trajectory(path: str | os.PathLike, trajectory: Trajectory, fmt: str | None = None,
                     source: dict | None = None, checked: Checked = Checked()) -> str:
    """Write ``trajectory`` to ``path`` atomically in ``fmt`` (default: from the suffix); return the format.

    ``checked``: what the path was checked against; the default, nothing, makes every file say
    that it was not collision-checked (a file never claims a check nobody made).
    """
    fmt = format_for(path, fmt)
    if fmt == "csv":
        text = csv_text(trajectory, checked)
    elif fmt == "json":
        document = json_document(trajectory, source, checked)
        text = json.dumps(document, allow_nan=False) + "\n"
    else:
        text = urscript_text(trajectory, checked=checked)
    atomic_write_text(path, text)
    return fmt


def read_trajectory_csv(path: str | os.PathLike) -> np.ndarray:
    """Load a trajectory CSV as an (N, 19) array [s, rad, rad/s, rad/s^2]; checks the header
    (after the comment line of a path that was not collision-checked)."""
    lines = Path(path).read_text().splitlines()
    if lines and lines[0].startswith("# kgp: "):
        lines = lines[1:]
    if not lines or lines[0] != ",".join(TRAJECTORY_COLUMNS):
        raise TrajectoryError(f"{path}: not a kgp trajectory CSV (header must be {','.join(TRAJECTORY_COLUMNS)})")
    table = np.array([[float(x) for x in line.split(",")] for line in lines[1:]], dtype=float).reshape(-1, 19)
    if not np.all(np.isfinite(table)):
        raise TrajectoryError(f"{path}: a NaN or infinite number")
    return table
