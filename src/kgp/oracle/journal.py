"""The append-only journal beside an oracle file: one JSON line per finished problem.

Between two atomic rewrites of the HDF5 file, every finished problem is
appended here and flushed, so a crash (even ``kill -9``) loses at most the
problems still being planned. The first line holds the run's settings (and,
for a run with the worker's arm, the motion's sha256 and source); a torn
last line (the process died mid-write) is ignored when the journal is replayed.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import IO

from kgp._io import atomic_write_text
from kgp.errors import FormatError
from kgp.formats import ORACLE_JOURNAL_FORMAT
from kgp.oracle.dataset import OracleRecord, OracleSettings

log = logging.getLogger(__name__)


def journal_path(out: str | os.PathLike) -> Path:
    """``<out>.journal``."""
    out = Path(out)
    return out.with_name(out.name + ".journal")


def _header(path: Path, line: str) -> dict:
    try:
        header = json.loads(line)
    except json.JSONDecodeError:
        raise FormatError(f"{path}: the first line is not a journal header; delete the journal to start over") from None
    if not isinstance(header, dict) or header.get("format") != ORACLE_JOURNAL_FORMAT:
        raise FormatError(f"{path}: not a {ORACLE_JOURNAL_FORMAT} journal")
    return header


def journal_header(path: Path) -> dict | None:
    """The journal's first line as a dict; None without a journal (or with an empty one)."""
    if not path.exists():
        return None
    with open(path, encoding="utf-8") as handle:
        first = handle.readline()
    return _header(path, first) if first.strip() else None


def journal_motion(path: Path) -> dict | None:
    """``{"sha256": ..., "source": ...}`` of the motion a journal's run used; None without a human or a journal."""
    if not path.exists():
        return None
    with open(path, encoding="utf-8") as handle:
        first = handle.readline()
    if not first.strip():
        return None
    human = _header(path, first).get("human")
    return dict(human) if isinstance(human, dict) else None


def read_journal(path: Path) -> tuple[OracleSettings | None, list[OracleRecord]]:
    """The settings and records in a journal; (None, []) if there is none."""
    if not path.exists():
        return None, []
    lines = path.read_text().split("\n")
    if not lines or not lines[0].strip():
        return None, []
    header = _header(path, lines[0])
    settings = OracleSettings.from_attrs(header.get("settings", {}), str(path))
    records = []
    body = lines[1:]
    last = max((i for i, line in enumerate(body) if line.strip()), default=-1)
    for i, line in enumerate(body):
        if not line.strip():
            continue
        try:
            records.append(OracleRecord.from_json(json.loads(line)))
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            if i == last:  # torn by a crash mid-write
                log.info("%s: ignoring a torn last line", path)
                continue
            raise FormatError(f"{path}: line {i + 2} is damaged; delete the journal to drop the unsaved problems") from None
    return settings, records


class Journal:
    """Appends records to ``path``, one flushed JSON line each."""

    def __init__(self, path: Path, settings: OracleSettings, motion: dict | None = None, run: dict | None = None) -> None:
        """``run``: more about the run that a resume must match (a DAgger round's settings), stored as ``"run"``."""
        self.path = path
        header: dict = {"format": ORACLE_JOURNAL_FORMAT, "settings": settings.to_attrs()}
        if motion is not None:  # a static run's header stays exactly as it was
            header["human"] = motion
        if run is not None:
            header["run"] = run
        self._header = json.dumps(header) + "\n"
        self._handle: IO[str] | None = None
        self.reset()

    def reset(self) -> None:
        """Start over with just the header (after the HDF5 file took every record)."""
        self.close()
        atomic_write_text(self.path, self._header)
        self._handle = open(self.path, "a", encoding="utf-8")

    def append(self, record: OracleRecord) -> None:
        assert self._handle is not None
        self._handle.write(json.dumps(record.to_json(), allow_nan=False) + "\n")
        self._handle.flush()

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def remove(self) -> None:
        self.close()
        self.path.unlink(missing_ok=True)
