"""``kgp plan --queries FILE.csv``: every query of a CSV planned on all cores into one results file (JSON lines)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from kgp.cli._common import console
from kgp.cli._tables import key_values, print_rows


def plan_queries(queries: Path, workspace: Path | None, out: Path | None, planner: str, options: dict, model: Path | None,
                 time_limit: float, seed: int, backend: str, motion_check: str, degrees: bool, jobs: int, force: bool,
                 others: dict[str, bool]) -> None:
    """Plan every row of ``queries`` in ``workspace`` into ``out`` (docs/formats.md "Batch planning"), resuming what
    ``out``'s journal holds; ``others``: the single-query options given (each refused here)."""
    from kgp.cli._common import check_outputs
    from kgp.errors import InputError
    from kgp.parallel.journal import JournalWriter
    from kgp.planner.batch import BatchSettings, plan_batch
    from kgp.planner.pathfile import path_document
    from kgp.planner.queryfile import journal_path, plans_header, read_queries, resumed, write_plans
    from kgp.world.workspace import load_workspace

    given = [name for name, value in others.items() if value]
    if given:
        raise InputError(f"--queries plans a file of queries into --out; drop {', '.join(given)}")
    if workspace is None or out is None:
        raise InputError("--queries needs --workspace (the cell) and --out (the results file, JSON lines)")
    check_outputs({"--out": out}, force)
    scene = load_workspace(workspace)
    starts, goals, digest = read_queries(queries, degrees)
    settings = BatchSettings(planner=planner, model=None if model is None else str(model), options=options,
                             time_limit=time_limit, seed=seed, backend=backend, motion_check=motion_check)
    header = plans_header(scene.name, str(queries), digest, len(starts),
                          {"planner": planner, **({"options": options} if options else {}), "model": settings.model,
                           "time_limit_s": time_limit, "seed": seed,
                           "backend": backend, "motion_check": motion_check, "degrees": degrees})
    done = resumed(out, header, force)
    t0 = time.perf_counter()
    with JournalWriter(journal_path(out), header, keep=bool(done)) as journal:
        for row, result in plan_batch(scene, starts, goals, settings, jobs, skip=done):
            line = {"row": row, **path_document(result, scene.name, starts[row], goals[row], robot=scene.robot)}
            journal.append(line)
            done[row] = line
    wall = time.perf_counter() - t0
    write_plans(out, header, done)
    journal_path(out).unlink(missing_ok=True)
    _summary(done, planner, scene.name, wall, out)


def _summary(lines: dict[int, dict], planner: str, workspace: str, wall: float, out: Path) -> None:
    solved = [line for line in lines.values() if line["success"]]
    times = np.array([line["planning_time_s"] for line in lines.values() if line["status"] != "refused"]) * 1000
    table = key_values(f"{planner} on {workspace}: {len(lines)} queries")
    table.add_row("solved", f"{len(solved)} of {len(lines)}")
    refused = sum(line["status"] == "refused" for line in lines.values())
    if refused:
        table.add_row("refused", f"{refused} (an end in collision or outside the limits)")
    if len(times):
        table.add_row("planning time median / p95", f"{np.median(times):.2f} / {np.percentile(times, 95):.2f} ms")
    table.add_row("wall time (this run)", f"{wall:.1f} s")
    print_rows(table)
    console.print(f"wrote {out}")
