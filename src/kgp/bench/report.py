"""What a benchmark run writes: runs.csv, summary.json/.md, per-workspace success, plots.

The summary is computed from the run records alone (the rows of runs.csv), so
anyone can recompute it from the CSV. Cost statistics are over successful
runs; time statistics over every run (a failure took its time too), as the
paper's table reports them; the paper gives mean +- std, we add median and p95.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from kgp.files.atomic import atomic_path, atomic_write_text
from kgp.files.formats import BENCH_RUN_COLUMNS, BENCH_SUMMARY_FORMAT

#: The paper's Table (section V-A) and unseen-workspace table, for side-by-side reports.
PAPER_TABLE = {
    "rrt": {"cost_mean": 1.695, "cost_std": 0.725, "time_mean": 0.335, "time_std": 0.650, "success_rate": 0.935},
    "kg-a": {"cost_mean": 1.362, "cost_std": 0.227, "time_mean": 0.476, "time_std": 0.135, "success_rate": 0.929},
    "kg-b": {"cost_mean": 1.023, "cost_std": 0.130, "time_mean": 0.197, "time_std": 0.053, "success_rate": 0.881},
    "rrtstar@10%": {"cost_mean": 1.078, "cost_std": 0.138, "time_mean": 3.700, "time_std": 2.421, "success_rate": 0.702},
    "rrtstar@30%": {"cost_mean": 1.151, "cost_std": 0.162, "time_mean": 2.072, "time_std": 1.372, "success_rate": 0.755},
    "bfmt@10%": {"cost_mean": 1.082, "cost_std": 0.137, "time_mean": 0.541, "time_std": 0.148, "success_rate": 0.911},
    "bfmt@30%": {"cost_mean": 1.167, "cost_std": 0.173, "time_mean": 0.417, "time_std": 0.131, "success_rate": 0.965},
}
PAPER_UNSEEN = {"a": 0.940, "b": 0.880, "c": 0.810, "overall": 0.876}


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"mean": None, "std": None, "median": None, "p95": None}
    a = np.asarray(values, dtype=float)
    return {"mean": float(a.mean()), "std": float(a.std(ddof=1)) if len(a) > 1 else 0.0,
            "median": float(np.median(a)), "p95": float(np.percentile(a, 95))}


def summarize(records: list[dict[str, Any]], rows: Iterable[str]) -> dict[str, Any]:
    """Per-row and per-workspace statistics of run records (dicts with :data:`BENCH_RUN_COLUMNS`)."""
    planners: dict[str, Any] = {}
    workspaces = list(dict.fromkeys(r["workspace"] for r in records))
    for label in rows:
        everything = [r for r in records if r["planner"] == label]
        # a refused query (an endpoint in collision or outside the limits under this run's
        # checker) has no answer: counted apart, not as the planner's failure
        mine = [r for r in everything if r["status"] != "refused"]
        ok = [r for r in mine if r["success"]]
        sources: dict[str, int] = {}
        for r in mine:
            if r.get("reference_source"):
                sources[r["reference_source"]] = sources.get(r["reference_source"], 0) + 1
        planners[label] = {
            "runs": len(mine),
            "refused": len(everything) - len(mine),
            "successes": len(ok),
            "success_rate": len(ok) / len(mine) if mine else None,
            "cost_m": _stats([r["ee_path_length_m"] for r in ok]),
            "joint_cost_rad": _stats([r["joint_path_length_rad"] for r in ok]),
            "time_s": _stats([r["planning_time_s"] for r in mine]),
            "collision_checks": _stats([float(r["collision_checks"]) for r in mine]),
            "statuses": {s: sum(r["status"] == s for r in everything) for s in sorted({r["status"] for r in everything})},
            "reference_sources": sources,
            "per_workspace": {
                w: {"runs": sum(r["workspace"] == w for r in mine), "successes": sum(r["workspace"] == w for r in ok)}
                for w in workspaces
            },
        }
    return {"format": BENCH_SUMMARY_FORMAT, "problems": len({(r["workspace"], r["problem"]) for r in records}),
            "workspaces": workspaces, "planners": planners}


def _csv_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    return str(value)


def write_csv(path: Path, columns: tuple[str, ...], records: list[dict[str, Any]]) -> None:
    """``records`` as a CSV file with ``columns`` (missing values and NaN empty), written atomically."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for r in records:
        writer.writerow([_csv_value(r.get(c)) for c in columns])
    atomic_write_text(path, buffer.getvalue())


def write_runs_csv(path: Path, records: list[dict[str, Any]]) -> None:
    write_csv(path, BENCH_RUN_COLUMNS, records)


def read_runs_csv(path: str | os.PathLike) -> list[dict[str, Any]]:
    """runs.csv back into records (the types :func:`summarize` expects)."""
    ints = {"problem", "collision_checks", "network_calls", "attempts", "waypoints"}
    floats = {"margin", "planning_time_s", "ee_path_length_m", "joint_path_length_rad", "reference_cost_m", "target_cost_m"}
    out = []
    with open(path, newline="", encoding="utf-8") as handle:
        for raw in csv.DictReader(handle):
            record: dict[str, Any] = {}
            for key, text in raw.items():
                if key in ints:
                    record[key] = int(text)
                elif key in floats:
                    record[key] = float(text) if text else (None if key == "margin" else math.nan)
                elif key == "success":
                    record[key] = text == "true"
                else:
                    record[key] = text
            out.append(record)
    return out


def _pm(stats: dict[str, Any], digits: int = 3) -> str:
    if stats["mean"] is None:
        return "-"
    return f"{stats['mean']:.{digits}f} ± {stats['std']:.{digits}f}"


def _num(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def table_rows(summary: dict[str, Any]) -> list[list[str]]:
    """The paper's table: planner, cost mean ± std, time mean ± std, time median, p95, success."""
    out = []
    for label, s in summary["planners"].items():
        rate = "-" if s["success_rate"] is None else f"{s['success_rate'] * 100:.1f}% ({s['successes']}/{s['runs']})"
        out.append([label, _pm(s["cost_m"]), _pm(s["time_s"]), _num(s["time_s"]["median"]), _num(s["time_s"]["p95"]),
                    rate, _num(s["collision_checks"]["mean"], 0)])
    return out


TABLE_HEADER = ["Planner", "Path cost (m)", "Planning time (s)", "Median time (s)", "p95 time (s)", "Success rate", "Checks (mean)"]


def workspace_rows(summary: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Success per workspace (columns: planners), with an overall row: the unseen-workspace table."""
    labels = list(summary["planners"])
    rows = []
    for w in summary["workspaces"]:
        cells = [w]
        for label in labels:
            c = summary["planners"][label]["per_workspace"][w]
            cells.append(f"{c['successes'] / c['runs'] * 100:.1f}% ({c['successes']}/{c['runs']})" if c["runs"] else "-")
        rows.append(cells)
    overall = ["overall"] + [
        "-" if summary["planners"][lab]["success_rate"] is None else f"{summary['planners'][lab]['success_rate'] * 100:.1f}%"
        for lab in labels
    ]
    return ["Workspace", *labels], rows + [overall]


def _markdown(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def summary_markdown(summary: dict[str, Any], meta: dict[str, Any]) -> str:
    parts = [f"# Benchmark summary\n\n{summary['problems']} problems from {meta.get('source', '?')}; "
             f"max time {meta.get('max_time_s')} s per row and problem; seed {meta.get('seed')}; "
             f"{meta.get('workers', '?')} worker(s), {meta.get('wall_s', 0):.1f} s wall time for the last call.",
             "Cost: EE (flange) path length of successful runs; time: wall-clock of every run, warm; "
             "margin rows (`@10%`) succeed only with a path of cost <= (1 + margin) x the reference.",
             _markdown(TABLE_HEADER, table_rows(summary))]
    notes = []
    for label, s in summary["planners"].items():
        other = {k: v for k, v in s["reference_sources"].items() if k != "kg-b"}
        if other:
            notes.append(f"- `{label}`: reference cost from " + ", ".join(f"{k} on {v} problem(s)" for k, v in sorted(other.items()))
                         + " (kg-b failed there" + ("; `none`: no reference found, any valid path counted" if "none" in other else "") + ").")
    if notes:
        parts.append("## Reference costs\n\n" + "\n".join(notes))
    refused = {label: s["refused"] for label, s in summary["planners"].items() if s.get("refused")}
    if refused:
        parts.append("## Refused problems\n\n" + "\n".join(
            f"- `{label}`: {n} problem(s) refused (the start or goal is in collision or outside the joint limits "
            "under this run's checker); left out of its runs and success rate." for label, n in refused.items())
            + ("\n\nThe problem files refused:" if meta.get("refused_problems") else "")
            + "".join(f"\n- {line}" for line in meta.get("refused_problems", ())))
    header, rows = workspace_rows(summary)
    parts.append("## Success per workspace\n\n" + _markdown(header, rows))
    return "\n\n".join(parts) + "\n"


def write_plots(out: Path, records: list[dict[str, Any]], summary: dict[str, Any]) -> list[Path]:
    """cost.png, time.png (distributions per row) and success_by_workspace.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(summary["planners"])
    written = []
    for name, key, only_ok, ylabel, log in (("cost.png", "ee_path_length_m", True, "EE path cost [m] (successful runs)", False),
                                            ("time.png", "planning_time_s", False, "planning time [s] (all runs)", True)):
        data = [[r[key] for r in records if r["planner"] == lab and (r["success"] or not only_ok)] for lab in labels]
        fig, ax = plt.subplots(figsize=(max(6, 1.1 * len(labels)), 4))
        shown = [d if d else [math.nan] for d in data]
        ax.boxplot(shown, showfliers=True)
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=30, ha="right")
        ax.set_ylabel(ylabel)
        if log and any(d for d in data):
            ax.set_yscale("log")
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        with atomic_path(out / name) as tmp:
            fig.savefig(tmp, format="png", dpi=120)
        plt.close(fig)
        written.append(out / name)
    workspaces = summary["workspaces"]
    fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(workspaces) * max(1, len(labels)) / 2), 4))
    width = 0.8 / max(1, len(labels))
    for i, lab in enumerate(labels):
        per = summary["planners"][lab]["per_workspace"]
        rates = [per[w]["successes"] / per[w]["runs"] * 100 if per[w]["runs"] else 0 for w in workspaces]
        ax.bar(np.arange(len(workspaces)) + i * width, rates, width, label=lab)
    ax.set_xticks(np.arange(len(workspaces)) + 0.4 - width / 2, workspaces)
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(0, 105)
    ax.legend(fontsize="small", ncols=min(4, len(labels)))
    fig.tight_layout()
    with atomic_path(out / "success_by_workspace.png") as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    plt.close(fig)
    written.append(out / "success_by_workspace.png")
    return written


def write_report(out: Path, records: list[dict[str, Any]], rows: list[str], meta: dict[str, Any]) -> dict[str, Any]:
    """Write runs.csv, summary.json, summary.md, workspaces.csv and the plots; return the summary."""
    out = Path(out)
    write_runs_csv(out / "runs.csv", records)
    summary = summarize(records, rows)
    summary["run"] = meta
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    atomic_write_text(out / "summary.md", summary_markdown(summary, meta))
    header, wrows = workspace_rows(summary)
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows([header, *wrows])
    atomic_write_text(out / "workspaces.csv", buffer.getvalue())
    write_plots(out, records, summary)
    return summary
