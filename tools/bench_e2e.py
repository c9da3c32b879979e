"""Planners end to end with each collision checker backend, side by side on the same problems.

Run:  python tools/bench_e2e.py [--data data/oracle-800.h5] [--limit 60] [--time 1.0]
        [--planners kg-b kg-hybrid rrtconnect]

Problems: the first ``--limit`` of the dataset's test split, spread over its
workspaces. For each problem every planner runs with the fast and then the
pybullet backend (interleaved, so both see the same machine load); OMPL
planners simplify their path (as the oracle and MoveIt do). Every solved path
is re-validated end to end by the planner itself. Prints per planner and
backend: success, median / p95 planning time, collision checks per query.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from kgp.collision import BACKENDS, CollisionChecker
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner, needs_model


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/oracle-800.h5")
    parser.add_argument("--model", default=None, help="checkpoint (default: the shipped kg-static)")
    parser.add_argument("--limit", type=int, default=60)
    parser.add_argument("--time", type=float, default=1.0, help="time limit per query [s]")
    parser.add_argument("--planners", nargs="+", default=["kg-b", "kg-hybrid", "rrtconnect"])
    args = parser.parse_args()
    import sys

    sys.path.insert(0, os.path.dirname(__file__))
    from eval_planners import dataset_queries  # the same problem selection as that tool

    workspaces, queries = dataset_queries(args.data, args.limit)
    model = resolve_model(args.model, "ur5e")
    checkers = {(name, b): CollisionChecker(w, backend=b) for name, w in workspaces.items() for b in BACKENDS}
    planners = {name: make_planner(name, model=model) if needs_model(name) else make_planner(name, simplify=True)
                for name in args.planners}
    w, a, b, _ = queries[0]
    for planner in planners.values():  # warm: compiled kernels, OMPL, torch
        for backend in BACKENDS:
            planner.plan(checkers[(w, backend)], a, b, time_limit=args.time)
    results: dict[tuple[str, str], list] = {}
    began = time.perf_counter()
    for w, a, b, _ in queries:
        for name, planner in planners.items():
            for backend in BACKENDS:
                results.setdefault((name, backend), []).append(planner.plan(checkers[(w, backend)], a, b, time_limit=args.time, seed=0))
    print(f"{len(queries)} test problems of {args.data}, time limit {args.time} s, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f}, {time.perf_counter() - began:.0f} s")
    print("| planner | backend | success | median [ms] | p95 [ms] | checks / query | median speed-up |")
    print("|---|---|---|---|---|---|---|")
    for name in planners:
        medians = {}
        for backend in BACKENDS:
            rows = results[(name, backend)]
            times = np.array([r.planning_time_s for r in rows]) * 1000
            medians[backend] = float(np.median(times))
            ok = sum(r.success for r in rows)
            speed = "" if backend == "fast" else f"{medians['pybullet'] / medians['fast']:.1f}x"
            print(f"| {name} | {backend} | {ok}/{len(rows)} | {np.median(times):.1f} | {np.percentile(times, 95):.1f} | "
                  f"{np.mean([r.collision_checks for r in rows]):,.0f} | {speed} |")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
