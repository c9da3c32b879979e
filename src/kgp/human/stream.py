"""The worker's arm as a sensor streams it: timestamped poses read as the loop needs them.

:class:`StreamedMotion` answers :meth:`~StreamedMotion.at` like a :class:`~kgp.human.motion.HumanMotion`
(it is one over the samples that have arrived), reading more samples from its source until one at or
past the asked time has come, or the source has ended (then the last pose holds, as after a file's
last sample). So ``kgp simulate`` runs the same loop on a stream as on a motion file. Two sources
(docs/formats.md, "Streamed arm poses"):

- :func:`csv_rows`: a motion CSV tailed as it grows (a sensor's logger appending to it); the stream
  ends when the file has not grown for ``wait_s``;
- :func:`json_rows`: JSON lines, one object a sample with the CSV's columns as keys (standard input).

Every sample is checked as the CSV reader checks it: finite numbers, strictly increasing times.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np

from kgp.errors import MotionError
from kgp.files.formats import MOTION_COLUMNS, STREAM_FIELDS
from kgp.files.reading import MAX_MOTION_CSV_BYTES, require_regular
from kgp.human.motion import HumanMotion

#: How often [s] a tailed CSV is polled for new lines.
POLL_S = 0.005


def _numbers(cells, where: str) -> list[float]:
    values = []
    for name, cell in zip(MOTION_COLUMNS, cells):
        try:
            value = float(cell)
        except (TypeError, ValueError):
            raise MotionError(f"{where}: {name} is not a number: {str(cell).strip()[:40]!r}") from None
        if isinstance(cell, bool) or not math.isfinite(value):
            raise MotionError(f"{where}: {name} is {cell!r}; values must be finite numbers")
        values.append(value)
    return values


def csv_rows(path: str | os.PathLike, wait_s: float = 1.0) -> Iterator[list[float]]:
    """Samples of a motion CSV (header :data:`kgp.files.formats.MOTION_COLUMNS`) as lines are appended to it;
    ends once no new line has come for ``wait_s`` [s]."""
    path = Path(path)
    require_regular(path, "motion", MotionError)
    read, line_number, partial = 0, 0, ""
    with path.open("r", newline="") as handle:
        quiet_since = time.monotonic()
        while True:
            chunk = handle.readline()
            if not chunk or not chunk.endswith("\n"):
                partial += chunk
                if time.monotonic() - quiet_since > wait_s:
                    break
                time.sleep(POLL_S)
                continue
            quiet_since = time.monotonic()
            line, partial = partial + chunk, ""
            read += len(line)
            if read > MAX_MOTION_CSV_BYTES:
                raise MotionError(f"{path}: more than {MAX_MOTION_CSV_BYTES} bytes streamed")
            line_number += 1
            cells = [cell.strip() for cell in line.strip().split(",")]
            if line_number == 1:
                if cells != list(MOTION_COLUMNS):
                    raise MotionError(f"{path}: line 1: header must be exactly {','.join(MOTION_COLUMNS)}")
                continue
            if cells == [""]:
                continue
            if len(cells) != len(MOTION_COLUMNS):
                raise MotionError(f"{path}: line {line_number}: {len(cells)} values, expected {len(MOTION_COLUMNS)}")
            yield _numbers(cells, f"{path}: line {line_number}")
    if partial.strip():
        line_number += 1
        cells = [cell.strip() for cell in partial.strip().split(",")]
        if line_number > 1 and len(cells) == len(MOTION_COLUMNS):
            yield _numbers(cells, f"{path}: line {line_number}")


def json_rows(stream: IO[str], name: str = "<stdin>") -> Iterator[list[float]]:
    """Samples of JSON lines, each an object with exactly the keys :data:`kgp.files.formats.STREAM_FIELDS`."""
    for line_number, line in enumerate(stream, start=1):
        if not line.strip():
            continue
        where = f"{name}: line {line_number}"
        try:
            sample = json.loads(line)
        except ValueError:
            raise MotionError(f"{where}: not a JSON object") from None
        if not isinstance(sample, dict) or set(sample) != set(STREAM_FIELDS):
            raise MotionError(f"{where}: a sample is an object with the keys {','.join(STREAM_FIELDS)}")
        yield _numbers([sample[key] for key in STREAM_FIELDS], where)


class StreamedMotion:
    """The arm's joints over time as ``rows`` (t, then the 12 joint coordinates [m]) arrive; ``source``
    names them in messages. The first sample is read at once (a stream without one is refused)."""

    def __init__(self, rows: Iterator[list[float]], source: str) -> None:
        self.source = source
        self._rows, self._samples, self._ended = rows, [], False
        self._motion: HumanMotion | None = None
        self._read_past(-math.inf)
        if not self._samples:
            raise MotionError(f"{source}: no samples")

    def _read_past(self, t: float) -> None:
        """Read samples until one at or after ``t`` [s] has come, or the source ends."""
        grew = False
        while not self._ended and (not self._samples or self._samples[-1][0] < t):
            row = next(self._rows, None)
            if row is None:
                self._ended = True
                break
            if self._samples and row[0] <= self._samples[-1][0]:
                raise MotionError(f"{self.source}: t={row[0]!r} does not come after t={self._samples[-1][0]!r}; "
                                  "times must strictly increase")
            self._samples.append(row)
            grew = True
        if grew:
            data = np.asarray(self._samples, dtype=float)
            self._motion = HumanMotion(times=data[:, 0], joints=data[:, 1:].reshape(-1, 4, 3))

    @property
    def arrived(self) -> HumanMotion:
        """The motion of the samples that have arrived so far."""
        return self._motion

    @property
    def start(self) -> float:
        return self._motion.start

    @property
    def end(self) -> float:
        return self._motion.end

    def at(self, t) -> np.ndarray:
        """Joints at time(s) ``t`` [s], as :meth:`kgp.human.motion.HumanMotion.at`; reads the stream up to them."""
        t_arr = np.asarray(t, dtype=float)
        if t_arr.size:
            self._read_past(float(np.max(t_arr)))
        return self._motion.at(t)
