"""Streamed arm poses (kgp.human.stream): a CSV read as it grows, JSON lines, and what they refuse."""

from __future__ import annotations

import io
import json
import threading
import time

import numpy as np
import pytest

from kgp.errors import MotionError
from kgp.files.formats import MOTION_COLUMNS, STREAM_FIELDS
from kgp.human import HumanMotion
from kgp.human.stream import StreamedMotion, csv_rows, json_rows


def _motion(seed: int, samples: int = 40) -> HumanMotion:
    rng = np.random.default_rng(seed)
    return HumanMotion(np.cumsum(rng.uniform(0.01, 0.05, samples)), rng.uniform(-1, 1, (samples, 4, 3)))


def _line(t, pose) -> str:
    return ",".join(repr(float(v)) for v in [t, *np.ravel(pose)]) + "\n"


@pytest.mark.parametrize("seed", [0, 1])
def test_a_growing_csv_answers_as_the_whole_motion(tmp_path, seed):
    """Samples appended while the stream is read (half a line at a time) give the interpolation of the whole file."""
    motion = _motion(seed)
    path = tmp_path / "live.csv"
    path.write_text(",".join(MOTION_COLUMNS) + "\n")

    def append() -> None:
        with path.open("a") as handle:
            for t, pose in zip(motion.times, motion.joints):
                line = _line(t, pose)
                handle.write(line[:10])
                handle.flush()
                time.sleep(0.001)
                handle.write(line[10:])
                handle.flush()

    writer = threading.Thread(target=append)
    writer.start()
    streamed = StreamedMotion(csv_rows(path, wait_s=2.0), str(path))
    times = np.random.default_rng(seed).uniform(motion.start, motion.end, 50)
    for t in np.sort(times):  # asked in time order, as the loop asks
        assert np.allclose(streamed.at(t), motion.at(t), atol=0, rtol=0)
    writer.join()
    assert np.array_equal(streamed.at(motion.end + 1.0), motion.joints[-1])  # the last pose holds after the end


def test_json_lines_and_what_they_refuse():
    motion = _motion(2, samples=5)
    lines = [json.dumps(dict(zip(STREAM_FIELDS, [t, *p.ravel().tolist()]))) for t, p in zip(motion.times, motion.joints)]
    streamed = StreamedMotion(json_rows(io.StringIO("\n".join(lines) + "\n")), "<stdin>")
    assert np.array_equal(streamed.at(motion.times), motion.joints)
    for text, expected in (('{"t": 0}\n', "keys"), ("[1, 2]\n", "keys"), ("nope\n", "JSON"), ("", "no samples"),
                           (lines[1] + "\n" + lines[0] + "\n", "strictly increase"),
                           (lines[0].replace(repr(float(motion.times[0])), "NaN") + "\n", "finite")):
        with pytest.raises(MotionError, match=expected):
            StreamedMotion(json_rows(io.StringIO(text)), "<stdin>").at(motion.end)
