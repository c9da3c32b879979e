"""Two (or more) models side by side on the same queries, interleaved query by query.

Run:  python tools/compare_models.py MODEL_A MODEL_B ... --data DATA [--limit 960]
        [--planners kg-b kg-b-paper kg-hybrid] [--time 0.2]

The queries are tools/eval_planners.py's (the dataset's test split, ``--limit`` spread
over the workspaces). For every planner, each query is planned by every model in turn,
the order alternating from query to query, so a change in the machine's load reaches
all models alike (a 0.2 s limit makes success itself load-dependent). Prints per model
and planner: success, median / p95 planning time, repaired steps per query; then, for
each pair of models, the queries only one of them solved. Every solved path was
re-validated end to end by the planner. Used for docs/results.md (DAgger rounds).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from eval_planners import dataset_queries
from kgp.collision import CollisionChecker
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("models", nargs="+")
    parser.add_argument("--data", required=True)
    parser.add_argument("--limit", type=int, default=960)
    parser.add_argument("--planners", nargs="+", default=["kg-b", "kg-b-paper", "kg-hybrid"])
    parser.add_argument("--time", type=float, default=0.2)
    args = parser.parse_args()
    models = [resolve_model(m, "ur5e") for m in args.models]
    workspaces, queries = dataset_queries(args.data, args.limit)
    checkers = {name: CollisionChecker(w) for name, w in workspaces.items()}
    print(f"{len(queries)} problems, time limit {args.time} s, backend {next(iter(checkers.values())).backend}", flush=True)
    for name in args.planners:
        planners = [make_planner(name, model=m) for m in models]
        w, a, b, _ = queries[0]
        for planner in planners:
            planner.plan(checkers[w], a, b, time_limit=args.time)  # warm: compiled kernels, caches
        rows: list[list] = [[] for _ in planners]
        for i, (w, a, b, _) in enumerate(queries):
            order = range(len(planners)) if i % 2 == 0 else reversed(range(len(planners)))
            for k in order:
                rows[k].append(planners[k].plan(checkers[w], a, b, time_limit=args.time))
        for label, results in zip(args.models, rows):
            ok = np.array([r.success for r in results])
            times = np.array([r.planning_time_s for r in results]) * 1000
            print(f"{name:10s} {label}: success {ok.sum()}/{len(ok)} ({ok.mean():.1%}) | median {np.median(times):.1f} ms "
                  f"p95 {np.percentile(times, 95):.1f} ms | repaired steps {np.mean([r.repair_rounds for r in results]):.2f}",
                  flush=True)
        for x in range(len(rows)):
            for y in range(x + 1, len(rows)):
                sx = np.array([r.success for r in rows[x]])
                sy = np.array([r.success for r in rows[y]])
                print(f"{name:10s} only {args.models[x]}: {int((sx & ~sy).sum())}, only {args.models[y]}: {int((sy & ~sx).sum())}",
                      flush=True)
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
