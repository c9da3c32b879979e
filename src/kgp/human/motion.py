"""The worker's arm over time (:class:`HumanMotion`) and its CSV file.

The arm is four points, the *joints* shoulder, elbow, wrist and hand, where
"hand" is the hand's tip; three capsules join them: upper arm (shoulder ->
elbow), forearm (elbow -> wrist) and hand (wrist -> hand tip). A motion is
the four joints sampled at strictly increasing times, as a motion-capture
system records them (CSV, see docs/formats.md, "Human motion (CSV)").
:meth:`HumanMotion.at` gives the joints at any time (linear interpolation).
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kgp.errors import MotionError
from kgp.files.atomic import atomic_path
from kgp.files.formats import MOTION_COLUMNS
from kgp.files.reading import MAX_MOTION_CSV_BYTES, read_bounded_text

#: Most samples :func:`kgp.human.synthesize_motion` makes (``kgp human new``): kgp writes about 200 bytes a
#: sample, so every motion it writes reads back within :data:`kgp.files.reading.MAX_MOTION_CSV_BYTES`.
MAX_MOTION_SAMPLES = 1_000_000


def segment_lengths(joints: np.ndarray) -> np.ndarray:
    """Lengths [m] of the three segments of joints (..., 4, 3); shape (..., 3)."""
    joints = np.asarray(joints, dtype=float)
    return np.linalg.norm(np.diff(joints, axis=-2), axis=-1)


@dataclass(frozen=True, eq=False)
class HumanMotion:
    """The arm's joints over time.

    Attributes:
        times: sample times [s], (T,), finite and strictly increasing.
        joints: shoulder, elbow, wrist, hand tip at each time [m], (T, 4, 3).

    Both arrays are read-only copies. Between samples the joints are
    interpolated linearly, so segment lengths hold exactly only at samples.
    """

    times: np.ndarray
    joints: np.ndarray

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float)
        joints = np.array(self.joints, dtype=float)
        if times.ndim != 1 or len(times) == 0:
            raise MotionError(f"times must be a non-empty (T,) array [s], got shape {times.shape}")
        if joints.shape != (len(times), 4, 3):
            raise MotionError(f"joints must have shape (T, 4, 3) = ({len(times)}, 4, 3), got {joints.shape}")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(joints))):
            raise MotionError("times and joints must be finite numbers (no NaN or infinity)")
        steps = np.diff(times)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise MotionError(f"times must strictly increase; sample {i} at t={times[i]!r} s follows t={times[i - 1]!r} s")
        times.setflags(write=False)
        joints.setflags(write=False)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "joints", joints)

    def __len__(self) -> int:
        return len(self.times)

    @property
    def start(self) -> float:
        return float(self.times[0])

    @property
    def end(self) -> float:
        return float(self.times[-1])

    @property
    def duration(self) -> float:
        """Time from the first sample to the last [s]."""
        return self.end - self.start

    def at(self, t) -> np.ndarray:
        """Joints at time(s) ``t`` [s]: (4, 3) for a number, (N, 4, 3) for N times.

        Linear interpolation between samples; before the first sample the
        first pose holds, after the last the last one.
        """
        t_arr = np.asarray(t, dtype=float)
        flat = np.atleast_1d(t_arr).ravel()
        if len(self.times) == 1:
            out = np.broadcast_to(self.joints[0], (len(flat), 4, 3)).copy()
        else:
            clamped = np.clip(flat, self.times[0], self.times[-1])
            i = np.clip(np.searchsorted(self.times, clamped, side="right") - 1, 0, len(self.times) - 2)
            w = ((clamped - self.times[i]) / (self.times[i + 1] - self.times[i]))[:, None, None]
            out = (1.0 - w) * self.joints[i] + w * self.joints[i + 1]
        return out[0] if t_arr.ndim == 0 else out.reshape(t_arr.shape + (4, 3))


def read_motion_csv(path: str | os.PathLike) -> HumanMotion:
    """Read a motion CSV (header :data:`kgp.files.formats.MOTION_COLUMNS`); errors name the file and line."""
    path = Path(path)
    handle = io.StringIO(read_bounded_text(path, MAX_MOTION_CSV_BYTES, "motion", MotionError), newline="")
    rows: list[list[float]] = []
    with handle:
        try:
            reader = csv.reader(handle)
            header = next(reader, None)
            if header is None:
                raise MotionError(f"{path}: empty file; expected the header {','.join(MOTION_COLUMNS)}")
            names = [name.strip() for name in header]
            if names != list(MOTION_COLUMNS):
                raise MotionError(f"{path}: line 1: header must be exactly {','.join(MOTION_COLUMNS)}, got {','.join(header)}")
            for row in reader:
                line = reader.line_num
                if not row or all(not cell.strip() for cell in row):
                    continue
                if len(row) != len(MOTION_COLUMNS):
                    raise MotionError(f"{path}: line {line}: {len(row)} values, expected {len(MOTION_COLUMNS)} ({','.join(MOTION_COLUMNS)})")
                values = []
                for name, cell in zip(MOTION_COLUMNS, row):
                    try:
                        value = float(cell)
                    except ValueError:
                        raise MotionError(f"{path}: line {line}: {name} is not a number: {cell.strip()!r}") from None
                    if not math.isfinite(value):
                        raise MotionError(f"{path}: line {line}: {name} is {cell.strip()}; values must be finite numbers")
                    values.append(value)
                if rows and values[0] <= rows[-1][0]:
                    raise MotionError(
                        f"{path}: line {line}: t={row[0].strip()} does not come after t={rows[-1][0]!r}; times must strictly increase"
                    )
                rows.append(values)
        except csv.Error as exc:
            raise MotionError(f"{path}: not valid CSV: {exc}") from None
    if not rows:
        raise MotionError(f"{path}: no samples after the header")
    data = np.asarray(rows)
    return HumanMotion(times=data[:, 0], joints=data[:, 1:].reshape(-1, 4, 3))


def write_motion_csv(motion: HumanMotion, path: str | os.PathLike) -> None:
    """Write ``motion`` as CSV, atomically; numbers are written exactly (shortest round trip)."""
    flat = np.concatenate([motion.times[:, None], motion.joints.reshape(len(motion), 12)], axis=1)
    with atomic_path(path) as tmp:
        with tmp.open("w", newline="") as handle:
            handle.write(",".join(MOTION_COLUMNS) + "\n")
            for row in flat.tolist():
                handle.write(",".join(map(repr, row)) + "\n")
