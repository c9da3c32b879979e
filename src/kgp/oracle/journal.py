"""The append-only journal beside an oracle file: one JSON line per finished problem.

Between two atomic rewrites of the HDF5 file, every finished problem is
appended here and flushed (:class:`kgp.parallel.journal.JournalWriter`), so a crash
(even ``kill -9``) loses at most the problems still being planned. The first line
holds the run's settings (and, for a run with the worker's arm, the motion's sha256
and source); a torn last line (the process died mid-write) is ignored when the
journal is replayed.
"""

from __future__ import annotations

import os
from pathlib import Path

from kgp.files.formats import ORACLE_JOURNAL_FORMAT
from kgp.oracle.dataset import OracleRecord, OracleSettings
from kgp.parallel.journal import JournalWriter, read_header, read_lines


def journal_path(out: str | os.PathLike) -> Path:
    """``<out>.journal``."""
    out = Path(out)
    return out.with_name(out.name + ".journal")


def journal_header(path: Path) -> dict | None:
    """The journal's first line as a dict; None without a journal (or with an empty one)."""
    return read_header(path, ORACLE_JOURNAL_FORMAT)


def journal_motion(path: Path) -> dict | None:
    """``{"sha256": ..., "source": ...}`` of the motion a journal's run used; None without a human or a journal."""
    header = journal_header(path)
    human = None if header is None else header.get("human")
    return dict(human) if isinstance(human, dict) else None


def read_journal(path: Path) -> tuple[OracleSettings | None, list[OracleRecord]]:
    """The settings and records in a journal; (None, []) if there is none."""
    header, records = read_lines(path, ORACLE_JOURNAL_FORMAT, OracleRecord.from_json,
                                 "delete the journal to drop the unsaved problems")
    if header is None:
        return None, []
    return OracleSettings.from_attrs(header.get("settings", {}), str(path)), records


class Journal:
    """Appends records to ``path``, one flushed JSON line each; starts with just the header."""

    def __init__(self, path: Path, settings: OracleSettings, motion: dict | None = None, run: dict | None = None) -> None:
        """``run``: more about the run that a resume must match (a DAgger round's settings), stored as ``"run"``."""
        self.path = path
        header: dict = {"format": ORACLE_JOURNAL_FORMAT, "settings": settings.to_attrs()}
        if motion is not None:  # a static run's header stays exactly as it was
            header["human"] = motion
        if run is not None:
            header["run"] = run
        self._writer = JournalWriter(path, header)

    def reset(self) -> None:
        """Start over with just the header (after the HDF5 file took every record)."""
        self._writer.reset()

    def append(self, record: OracleRecord) -> None:
        self._writer.append(record.to_json())

    def close(self) -> None:
        self._writer.close()

    def remove(self) -> None:
        self._writer.remove()
