"""The files of batch planning (docs/formats.md): the queries CSV in, the ``kgp-plans/1`` results (JSON lines) out.

The results are written as they come into a journal beside the output (``OUT.journal``: a header line, one flushed
line per finished query, :mod:`kgp.parallel.journal`), so a stopped run resumes where it stopped (the same command:
the journal's header must match); once every query is planned the output is written atomically, its lines in the
queries' order, and the journal removed. A reader thus never sees half a results file.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from kgp.errors import FormatError, InputError
from kgp.files.atomic import atomic_write_text
from kgp.files.formats import PLANS_FORMAT, QUERY_COLUMNS
from kgp.files.reading import read_bounded_text
from kgp.parallel.journal import read_lines

#: The largest queries CSV read [bytes] (~600,000 queries of full-precision numbers).
MAX_QUERIES_CSV_BYTES = 128_000_000


def read_queries(path: str | os.PathLike, degrees: bool = False) -> tuple[np.ndarray, np.ndarray, str]:
    """(starts (N, 6) [rad], goals (N, 6) [rad], the file's SHA-256) of a queries CSV: the header
    :data:`kgp.files.formats.QUERY_COLUMNS`, then one query per line; blank lines and lines starting with ``#`` are
    skipped. Every refusal is one FormatError line naming the file and the line."""
    text = read_bounded_text(path, MAX_QUERIES_CSV_BYTES, "queries", FormatError)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    lines = [(n, line) for n, line in enumerate(text.splitlines(), 1) if line.strip() and not line.lstrip().startswith("#")]
    wanted = ",".join(QUERY_COLUMNS)
    if not lines or tuple(cell.strip() for cell in lines[0][1].split(",")) != QUERY_COLUMNS:
        where = f"line {lines[0][0]}" if lines else "the file is empty"
        raise FormatError(f"{path}: {where}: the header must be {wanted}")
    rows = []
    for number, line in lines[1:]:
        cells = line.split(",")
        if len(cells) != len(QUERY_COLUMNS):
            raise FormatError(f"{path}: line {number}: {len(QUERY_COLUMNS)} numbers (a start and a goal), got {len(cells)}")
        try:
            values = [float(cell) for cell in cells]
        except ValueError:
            raise FormatError(f"{path}: line {number}: not a number among {line.strip()!r}") from None
        if not np.isfinite(values).all():
            raise FormatError(f"{path}: line {number}: every value must be a finite number")
        rows.append(values)
    if not rows:
        raise FormatError(f"{path}: no queries after the header")
    queries = np.radians(rows) if degrees else np.array(rows, dtype=float)
    return queries[:, :6].copy(), queries[:, 6:].copy(), digest


def journal_path(out: str | os.PathLike) -> Path:
    """Where the results of ``out`` are journalled while the run lasts."""
    out = Path(out)
    return out.with_name(out.name + ".journal")


def plans_header(workspace: str, queries: str, digest: str, count: int, settings: dict) -> dict:
    """The results file's first line: what was planned and how (a resumed run must match it)."""
    return {"format": PLANS_FORMAT, "workspace": workspace, "queries": queries, "sha256": digest, "count": int(count),
            "settings": settings}


def _line(data: dict) -> dict:
    if not isinstance(data.get("row"), int) or not isinstance(data.get("waypoints"), list):
        raise ValueError("not a plan line")
    return data


def resumed(out: str | os.PathLike, header: dict, force: bool) -> dict[int, dict]:
    """The finished queries (row -> line) of ``out``'s journal from a run with this ``header``; {} without one.

    Raises:
        InputError: the journal holds another run (other queries, workspace or settings) and ``force`` is off.
    """
    journal = journal_path(out)
    old, lines = read_lines(journal, PLANS_FORMAT, _line, f"delete {journal} to plan every query again")
    if old is None:
        return {}
    if old != header:
        if force:
            return {}
        raise InputError(f"{journal} holds another run (other queries, workspace or settings); run the same "
                         "command to resume it, or add --force to start over")
    return {line["row"]: line for line in lines if 0 <= line["row"] < header["count"]}


def write_plans(out: str | os.PathLike, header: dict, lines: dict[int, dict]) -> None:
    """``out`` written atomically: the header, then every query's line in row order."""
    body = [json.dumps(header)] + [json.dumps(lines[row], allow_nan=False) for row in sorted(lines)]
    atomic_write_text(out, "\n".join(body) + "\n")


def read_plans(path: str | os.PathLike) -> tuple[dict, list[dict]]:
    """(header, lines in row order) of a results file (or of a run's journal)."""
    header, lines = read_lines(Path(path), PLANS_FORMAT, _line, "plan the queries again")
    if header is None:
        raise FormatError(f"{path}: not a {PLANS_FORMAT} file")
    return header, sorted(lines, key=lambda line: line["row"])
