"""Append-only JSON-lines journals: a header line, then one line per finished task.

The writer is the only process that touches a journal. Every line is written whole and
flushed before the writer goes on, so a crash (even ``kill -9``) loses at most the tasks
still running. The process may die in the middle of a line: that torn last line is
ignored when the journal is read, and cut off before the next line is appended, so it
never becomes a damaged line in the middle that every later run would stop at.

The header is a JSON object whose ``format`` names the journal's kind
(:data:`kgp.files.formats.ORACLE_JOURNAL_FORMAT`, :data:`kgp.files.formats.BENCH_JOURNAL_FORMAT`); it is
written atomically, so a journal never holds half a header.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, TypeVar

from kgp.errors import FormatError
from kgp.files.atomic import atomic_write_text
from kgp.files.reading import require_regular

log = logging.getLogger(__name__)

T = TypeVar("T")

#: What a line that fails to parse raises, besides a JSON error: a missing key, a wrong type or value.
_DAMAGE = (ValueError, KeyError, TypeError)


def read_header(path: Path, journal_format: str) -> dict[str, Any] | None:
    """The journal's first line; None without a journal (or with an empty one).

    Raises:
        FormatError: the first line is not a JSON object with ``"format": journal_format``.
    """
    if not path.exists():
        return None
    require_regular(path, "journal", FormatError)  # a FIFO in its place would hang the run
    with open(path, encoding="utf-8") as handle:
        first = handle.readline()
    return _header(path, first, journal_format) if first.strip() else None


def _header(path: Path, line: str, journal_format: str) -> dict[str, Any]:
    try:
        header = json.loads(line)
    except json.JSONDecodeError:
        raise FormatError(f"{path}: the first line is not a {journal_format} header; delete the journal to start over") from None
    if not isinstance(header, dict) or header.get("format") != journal_format:
        raise FormatError(f"{path}: not a {journal_format} journal")
    return header


def read_lines(path: Path, journal_format: str, parse: Callable[[dict], T],
               remedy: str) -> tuple[dict[str, Any] | None, list[T]]:
    """The header and the parsed lines of a journal; ``(None, [])`` without one.

    Args:
        parse: one line's JSON object -> the caller's value; a ``ValueError``, ``KeyError`` or
            ``TypeError`` marks the line damaged.
        remedy: what the user may do about a damaged line, appended to the error.

    Raises:
        FormatError: a bad header, or a damaged line that is not the last one (a torn last
            line is what a crash mid-write leaves: it is ignored, its task runs again).
    """
    if not path.exists():
        return None, []
    require_regular(path, "journal", FormatError)
    lines = [line for line in path.read_text(encoding="utf-8").split("\n") if line.strip()]
    if not lines:
        return None, []
    header = _header(path, lines[0], journal_format)
    values = []
    for number, line in enumerate(lines[1:], start=2):
        try:
            values.append(parse(json.loads(line)))
        except _DAMAGE:
            if number == len(lines):
                log.info("%s: ignoring a torn last line", path)
                continue
            raise FormatError(f"{path}: line {number} is damaged; {remedy}") from None
    return header, values


class JournalWriter:
    """Appends one flushed JSON line per finished task to ``path``.

    Args:
        header: the first line (a JSON object with ``format``).
        keep: the file already holds this journal: keep its lines (a torn last line is cut
            off) and append. Otherwise the file starts over with just the header.
    """

    def __init__(self, path: str | os.PathLike, header: dict[str, Any], keep: bool = False) -> None:
        self.path = Path(path)
        self._header = json.dumps(header) + "\n"
        self._handle: IO[str] | None = None
        if keep and self.path.exists() and self.path.stat().st_size:
            _cut_torn_tail(self.path)
            self._handle = open(self.path, "a", encoding="utf-8")
        else:
            self.reset()

    def reset(self) -> None:
        """Start over with just the header (once another file holds every line)."""
        self.close()
        atomic_write_text(self.path, self._header)
        self._handle = open(self.path, "a", encoding="utf-8")

    def append(self, line: dict[str, Any]) -> None:
        """Write ``line`` as one JSON line (NaN and infinity refused: they are not JSON) and flush it."""
        if self._handle is None:
            raise ValueError(f"{self.path}: the journal is closed")
        self._handle.write(json.dumps(line, allow_nan=False) + "\n")
        self._handle.flush()

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def remove(self) -> None:
        """Close and delete the journal (its lines are safe elsewhere)."""
        self.close()
        self.path.unlink(missing_ok=True)

    def __enter__(self) -> JournalWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _cut_torn_tail(path: Path) -> None:
    """Cut whatever follows the last newline: a line the previous writer did not finish."""
    text = path.read_bytes()
    if not text.endswith(b"\n"):
        with open(path, "r+b") as handle:
            handle.truncate(text.rfind(b"\n") + 1)
