"""The network call of the neural planners: kgp.model.inference (the fast path) beside torch.

Run:  python tools/bench_inference.py micro [--model kg-static] [--calls 3000]
      python tools/bench_inference.py e2e [--model kg-static] [--data data/oracle-800.h5] [--limit 960]
        [--planners kg-b-paper kg-b kg-hybrid] [--time 0.2]

``micro``: ``KGNet.predict`` on ws01 (5 boxes), warm, a new state every call, B = 1 (kg-a),
2 (kg-b's two branches) and 8; the two paths interleaved in blocks of 100 calls so that both
see the same machine load; median and p95 per call. With a model trained with the worker's arm,
also "new arm every call" (a dynamic re-plan rebuilds the shared-node plan each time).

``e2e``: the problems of tools/eval_planners.py (the dataset's test split, spread over the
workspaces); every problem is planned by every planner with the fast path on and off, the
order alternating per problem. Prints success, median / p95 planning time per planner and
path, how many problems changed outcome between the paths and on how many both returned
alike paths (as many waypoints, within 1e-4 rad).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def _micro(model, calls: int) -> None:
    from kgp.world.workspace import load_workspace

    corners = load_workspace(os.path.join(os.path.dirname(__file__), "..", "workspaces", "train", "ws01.yaml")).corners()
    rng = np.random.default_rng(0)
    humans = model.human_nodes
    arm = rng.uniform(-0.5, 0.5, (humans, 3)) if humans else None
    cases = [(1, False), (2, False), (8, False)] + ([(2, True)] if humans else [])
    print(f"KGNet.predict, {model.config.arch} hidden {model.config.hidden} x {model.config.layers}, {len(corners)} boxes, "
          f"{calls} calls per path and case, load average {os.getloadavg()[0]:.1f}")
    print("| B | case | fast median [us] | fast p95 | torch median [us] | torch p95 | speed-up (medians) |")
    print("|---|---|---|---|---|---|---|")
    for batch, moving in cases:
        states = rng.uniform(-np.pi, np.pi, (calls + 300, 2, batch, 6))
        arms = arm + rng.normal(0, 0.01, (calls + 300,) + arm.shape) if humans else [None] * (calls + 300)
        times = {True: [], False: []}
        for block in range(0, calls + 300, 100):
            for fast in ((True, False) if block % 200 == 0 else (False, True)):
                model.fast_inference = fast
                for i in range(block, min(block + 100, calls + 300)):
                    human = arms[i] if moving else arm
                    began = time.perf_counter()
                    model.predict(states[i, 0], states[i, 1], corners, human=human)
                    if i >= 300:  # the first 300 calls warm both paths
                        times[fast].append(time.perf_counter() - began)
        fast_t, torch_t = (np.array(times[k]) * 1e6 for k in (True, False))
        print(f"| {batch} | {'new arm every call' if moving else 'same workspace'} | {np.median(fast_t):.1f} | "
              f"{np.percentile(fast_t, 95):.1f} | {np.median(torch_t):.1f} | {np.percentile(torch_t, 95):.1f} | "
              f"{np.median(torch_t) / np.median(fast_t):.1f}x |")
    model.fast_inference = True


def _e2e(model, data: str, limit: int, planners: list[str], time_limit: float) -> None:
    sys.path.insert(0, os.path.dirname(__file__))
    from eval_planners import dataset_queries  # the same problem selection as that tool
    from kgp.collision import CollisionChecker
    from kgp.planner.registry import make_planner

    workspaces, queries = dataset_queries(data, limit)
    checkers = {name: CollisionChecker(w) for name, w in workspaces.items()}
    made = {name: make_planner(name, model=model) for name in planners}
    w, a, b, _ = queries[0]
    for planner in made.values():  # warm: compiled kernels, caches, both paths
        for fast in (True, False):
            model.fast_inference = fast
            planner.plan(checkers[w], a, b, time_limit=time_limit)
    results: dict[tuple[str, bool], list] = {}
    began = time.perf_counter()
    for index, (w, a, b, _) in enumerate(queries):
        for name, planner in made.items():
            for fast in ((True, False) if index % 2 == 0 else (False, True)):
                model.fast_inference = fast
                results.setdefault((name, fast), []).append(planner.plan(checkers[w], a, b, time_limit=time_limit, seed=0))
    model.fast_inference = True
    print(f"{len(queries)} test problems of {data}, time limit {time_limit} s, checker {next(iter(checkers.values())).backend}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}, {time.perf_counter() - began:.0f} s")
    print("| planner | network path | success | median [ms] | p95 [ms] | network calls / query | outcome changed | paths alike |")
    print("|---|---|---|---|---|---|---|---|")
    for name in made:
        fast_rows, torch_rows = results[(name, True)], results[(name, False)]
        changed = sum(f.success != t.success for f, t in zip(fast_rows, torch_rows))
        # the paths differ in the last float bits; "alike": both solved, as many waypoints, within 1e-4 rad
        alike = sum(f.success and t.success and f.waypoints.shape == t.waypoints.shape
                    and float(np.abs(f.waypoints - t.waypoints).max()) < 1e-4 for f, t in zip(fast_rows, torch_rows))
        for fast, rows in ((True, fast_rows), (False, torch_rows)):
            times = np.array([r.planning_time_s for r in rows]) * 1000
            ok = sum(r.success for r in rows)
            print(f"| {name} | {'fast (numba)' if fast else 'torch'} | {ok}/{len(rows)} ({ok / len(rows):.1%}) | "
                  f"{np.median(times):.2f} | {np.percentile(times, 95):.1f} | {np.mean([r.network_calls for r in rows]):.2f} | "
                  f"{changed if fast else ''} | {alike if fast else ''} |")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["micro", "e2e"])
    parser.add_argument("--model", default=None, help="checkpoint or shipped model name (default kg-static)")
    parser.add_argument("--calls", type=int, default=3000)
    parser.add_argument("--data", default="data/oracle-800.h5")
    parser.add_argument("--limit", type=int, default=960)
    parser.add_argument("--planners", nargs="+", default=["kg-b-paper", "kg-b", "kg-hybrid"])
    parser.add_argument("--time", type=float, default=0.2, help="time limit per query [s]")
    args = parser.parse_args()
    from kgp.planner.models import resolve_model

    model = resolve_model(args.model, "ur5e")
    if args.what == "micro":
        _micro(model, args.calls)
    else:
        _e2e(model, args.data, args.limit, args.planners, args.time)
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())
