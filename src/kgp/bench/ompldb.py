"""The benchmark as OMPL benchmark data: logs (``ompl-logs/<workspace>.log``) and the SQLite database ``ompl.db``.

We write OMPL's own benchmark log format (what ``ompl::tools::Benchmark``
writes) and build the database with OMPL's own importer
(``ompl.tools.readBenchmarkLog`` and ``computeViews``, the code behind
``ompl_benchmark_statistics.py``), so the schema is OMPL's by construction:
tables ``experiments``, ``plannerConfigs``, ``runs``, ``progress``, ``enums``
and the views Planner Arena reads.

Mapping: one *experiment* per workspace, one *run* per problem; the planner
configuration is the row label (``kg-b``, ``rrtstar@10%`` ...) with its
settings. Run columns: ``time`` [s], ``solved`` (the benchmark's success,
margin included), ``status`` (an enum), ``solution_length`` (joint-space
length [rad], OMPL's default path length), and the extra columns
``ee_path_length`` [m] (the paper's cost), ``collision_checks``,
``network_calls``, ``problem``, ``reference_cost`` [m], ``attempts``.
"""

from __future__ import annotations

import contextlib
import io
import math
import platform
import socket
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from kgp import __version__
from kgp.files.atomic import atomic_path, atomic_write_text

#: Folder (in the output folder) of the OMPL benchmark logs, one per workspace.
LOG_FOLDER = "ompl-logs"
#: OMPL's PlannerStatus names, in enum order (``enums`` table, name ``status``).
STATUS_ENUM = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
               "Approximate solution", "Exact solution", "Crash", "Abort", "Infeasible")
#: Our statuses (docs/formats.md, "Planning statuses") -> OMPL's enum value, the same for every planner family:
#: the time limit is "Timeout", a planner that gave up before it "Abort", an invalid path "Unknown status".
STATUS_VALUE = {"solved": 6, "approximate": 5, "timeout": 4, "failed": 8, "over-margin": 4, "invalid": 0}
#: Run properties: (log name, type, record key).
PROPERTIES = (
    ("time", "REAL", "planning_time_s"),
    ("solved", "BOOLEAN", "success"),
    ("status", "ENUM", "status"),
    ("solution length", "REAL", "joint_path_length_rad"),
    ("ee path length", "REAL", "ee_path_length_m"),
    ("collision checks", "INTEGER", "collision_checks"),
    ("network calls", "INTEGER", "network_calls"),
    ("problem", "INTEGER", "problem"),
    ("reference cost", "REAL", "reference_cost_m"),
    ("attempts", "INTEGER", "attempts"),
)


def _value(key: str, record: dict[str, Any]) -> str:
    value = record.get(key)
    if key == "status":
        return str(STATUS_VALUE.get(str(value), 0))
    if isinstance(value, bool):
        return "1" if value else "0"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "nan"
    return repr(value) if isinstance(value, float) else str(value)


def benchmark_logs(records: list[dict[str, Any]], rows: list[str], meta: dict[str, Any]) -> dict[str, str]:
    """The records as OMPL benchmark log texts: workspace name -> its experiment's log."""
    host = socket.gethostname() or "localhost"
    date = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S")
    cpu = f"{platform.processor() or platform.machine()}, {meta.get('cpus', '?')} cores"
    settings = "; ".join(f"{k}={v}" for k, v in sorted(meta.items()) if k not in ("wall_s",))
    logs = {}
    workspaces = list(dict.fromkeys(r["workspace"] for r in records))
    for workspace in workspaces:
        out = io.StringIO()
        mine = [r for r in records if r["workspace"] == workspace]
        problems = len({r["problem"] for r in mine})
        out.write(f"kgp version {__version__}\nExperiment {workspace}\n0 experiment properties\n")
        out.write(f"Running on {host}\nStarting at {date}\n<<<|\nkgp bench: {settings}\n|>>>\n<<<|\n{cpu}\n|>>>\n")
        out.write(f"{int(meta.get('seed', 0))} is the random seed\n{float(meta.get('max_time_s', 0))} seconds per run\n")
        out.write(f"0 MB per run\n{problems} runs per planner\n")
        out.write(f"{sum(r['planning_time_s'] for r in mine)!r} seconds spent to collect the data\n")
        out.write("1 enum types\nstatus|" + "|".join(STATUS_ENUM) + "\n")
        out.write(f"{len(rows)} planners\n")
        for label in rows:
            runs = [r for r in mine if r["planner"] == label]
            out.write(f"{label}\n")
            margin = runs[0]["margin"] if runs else None
            common = [f"margin REAL = {margin if margin is not None else 'nan'}"]
            out.write(f"{len(common)} common properties\n" + "".join(c + "\n" for c in common))
            out.write(f"{len(PROPERTIES)} properties for each run\n")
            out.write("".join(f"{name} {kind}\n" for name, kind, _ in PROPERTIES))
            out.write(f"{len(runs)} runs\n")
            for r in runs:
                out.write("".join(_value(key, r) + "; " for _, _, key in PROPERTIES) + "\n")
            out.write(".\n")
        logs[workspace] = out.getvalue()
    return logs


def write_ompl_db(out: Path, records: list[dict[str, Any]], rows: list[str], meta: dict[str, Any]) -> Path:
    """Write ``out/ompl-logs/<workspace>.log`` and build ``out/ompl.db`` from them with OMPL's importer.

    OMPL's importer reads one experiment per log file, hence one file per workspace.
    """
    from ompl.tools import computeViews, readBenchmarkLog

    out = Path(out)
    folder, db_path = out / LOG_FOLDER, out / "ompl.db"
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for workspace, text in benchmark_logs(records, rows, meta).items():
        paths.append(folder / f"{workspace}.log")
        atomic_write_text(paths[-1], text)
    with atomic_path(db_path) as tmp:
        tmp.unlink()  # the importer creates the file
        with contextlib.redirect_stdout(io.StringIO()):  # it prints a line per file and planner
            readBenchmarkLog(str(tmp), [str(p) for p in paths], False)
            computeViews(str(tmp), False)
    return db_path
