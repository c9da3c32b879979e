"""The shared JSON-lines journal: whole flushed lines, a torn last line ignored and cut, damage refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kgp.errors import FormatError
from kgp.parallel.journal import JournalWriter, read_header, read_lines

FORMAT = "kgp-test-journal/1"
HEADER = {"format": FORMAT, "settings": {"seed": 3}}


def _parse(data: dict) -> tuple[str, int]:
    return str(data["key"]), int(data["value"])


def _read(path):
    return read_lines(path, FORMAT, _parse, "delete it")


def test_lines_come_back_in_order_and_each_is_on_disk_once_appended(tmp_path, rng):
    path = tmp_path / "j.jsonl"
    values = [int(v) for v in rng.integers(0, 1000, size=20)]
    with JournalWriter(path, HEADER) as journal:
        for i, value in enumerate(values):
            journal.append({"key": f"k{i}", "value": value})
            # flushed: a reader sees the line before the writer closes (or dies)
            assert _read(path)[1][-1] == (f"k{i}", value)
    header, lines = _read(path)
    assert header == HEADER and lines == [(f"k{i}", v) for i, v in enumerate(values)]
    assert read_header(path, FORMAT) == HEADER


@pytest.mark.parametrize("seed", range(5))
def test_a_torn_last_line_is_ignored_then_cut_before_the_next_append(tmp_path, seed):
    rng = np.random.default_rng(seed)
    path = tmp_path / "j.jsonl"
    with JournalWriter(path, HEADER) as journal:
        for i in range(3):
            journal.append({"key": f"k{i}", "value": i})
    line = json.dumps({"key": "k3", "value": 3})
    with open(path, "a") as handle:  # killed while writing the fourth line
        handle.write(line[: int(rng.integers(1, len(line)))])
    assert [k for k, _ in _read(path)[1]] == ["k0", "k1", "k2"]
    with JournalWriter(path, HEADER, keep=True) as journal:  # the resumed run appends
        journal.append({"key": "k3", "value": 3})
    assert [k for k, _ in _read(path)[1]] == ["k0", "k1", "k2", "k3"]


def test_a_torn_first_record_is_cut_too(tmp_path):
    path = tmp_path / "j.jsonl"
    path.write_text(json.dumps(HEADER) + "\n" + '{"key": "k0", "va')
    assert _read(path) == (HEADER, [])
    with JournalWriter(path, HEADER, keep=True) as journal:
        journal.append({"key": "k0", "value": 0})
    assert _read(path)[1] == [("k0", 0)]


def test_a_damaged_middle_line_is_refused_with_its_number(tmp_path):
    path = tmp_path / "j.jsonl"
    path.write_text("\n".join([json.dumps(HEADER), '{"key": "k0", "value": 0}', '{"key": "k1"}', '{"key": "k2", "value": 2}']) + "\n")
    with pytest.raises(FormatError, match="line 3 is damaged; delete it"):
        _read(path)


def test_another_journal_or_no_header_is_refused(tmp_path):
    path = tmp_path / "j.jsonl"
    path.write_text(json.dumps({"format": "kgp-other/1"}) + "\n")
    with pytest.raises(FormatError, match=f"not a {FORMAT} journal"):
        _read(path)
    path.write_text("not json\n")
    with pytest.raises(FormatError, match="first line is not a"):
        read_header(path, FORMAT)


def test_reset_keeps_the_header_only_and_remove_deletes(tmp_path):
    path = tmp_path / "j.jsonl"
    journal = JournalWriter(path, HEADER)
    journal.append({"key": "k0", "value": 0})
    journal.reset()
    assert _read(path) == (HEADER, [])
    with pytest.raises(ValueError):
        journal.append({"key": "k1", "value": float("nan")})  # not JSON: refused, nothing written
    journal.remove()
    assert not path.exists() and _read(path) == (None, [])
