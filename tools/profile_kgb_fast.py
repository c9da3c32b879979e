"""Where a kg-b-fast query's time goes: its two kernels and the Python around them.

Run:  python tools/profile_kgb_fast.py [--data data/oracle-800.h5] [--limit 960] [--time 0.2] [--model kg-static]

Every problem (tools/eval_planners.py's selection) planned once, warm (each workspace once before timing).
``kgp.planner.kg_kernel.search`` and ``shorten`` and ``KGPlannerBFast._arrays`` (the packed scene, the network's
and the repair's arrays, the weights' version check) are wrapped with ``time.perf_counter``; what is left of
``planning_time_s`` is the rest of the planner's Python (``plan_query``, the branches' arrays, the claim). Medians and
means [us] over the queries not refused, and the same over the 40 queries around the median planning time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.planner import kg_fast, kg_kernel
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner

sys.path.insert(0, os.path.dirname(__file__))
from eval_planners import dataset_queries


def _timed(spent: dict, key: str, function):
    def wrapper(*args):
        began = time.perf_counter()
        try:
            return function(*args)
        finally:
            spent[key] += time.perf_counter() - began

    return wrapper


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/oracle-800.h5")
    parser.add_argument("--limit", type=int, default=960)
    parser.add_argument("--time", type=float, default=0.2, help="time limit per query [s]")
    parser.add_argument("--model", default="kg-static")
    args = parser.parse_args()
    workspaces, queries = dataset_queries(args.data, args.limit)
    checkers = {name: CollisionChecker(w).warm_up() for name, w in workspaces.items()}
    planner = make_planner("kg-b-fast", model=resolve_model(args.model, "ur5e"))
    spent = {"search kernel": 0.0, "shorten kernel": 0.0, "_arrays (Python)": 0.0}
    kg_kernel.search = _timed(spent, "search kernel", kg_kernel.search)
    kg_kernel.shorten = _timed(spent, "shorten kernel", kg_kernel.shorten)
    kg_fast.KGPlannerBFast._arrays = _timed(spent, "_arrays (Python)", kg_fast.KGPlannerBFast._arrays)
    for name, checker in checkers.items():
        w, a, b, _ = next(q for q in queries if q[0] == name)
        planner.plan(checker, a, b, args.time, 0)
    load = os.getloadavg()
    rows = {"planning_time_s": [], **{key: [] for key in spent}, "the rest (Python)": []}
    calls, checks = [], []
    for k, (w, a, b, _) in enumerate(queries):
        for key in spent:
            spent[key] = 0.0
        result = planner.plan(checkers[w], a, b, args.time, k)
        if result.status == "refused":
            continue
        rows["planning_time_s"].append(result.planning_time_s)
        for key, value in spent.items():
            rows[key].append(value)
        rows["the rest (Python)"].append(result.planning_time_s - sum(spent.values()))
        calls.append(result.network_calls)
        checks.append(result.collision_checks)
    print(f"{len(calls)} problems ({args.data} test split, {args.model}), time limit {args.time} s; load average "
          f"{load[0]:.2f} before, {os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores)")
    middle = np.argsort(rows["planning_time_s"])[len(calls) // 2 - 20:len(calls) // 2 + 20]
    print("| stage | median [us] | mean [us] | mean of the 40 median queries [us] |\n|---|---|---|---|")
    for key, values in rows.items():
        values = np.array(values) * 1e6
        print(f"| {key} | {np.median(values):.1f} | {np.mean(values):.1f} | {np.mean(values[middle]):.1f} |")
    print(f"network calls median {np.median(calls):.0f} (the 40: {np.mean(np.array(calls)[middle]):.1f}); states "
          f"evaluated median {np.median(checks):.0f} (the 40: {np.mean(np.array(checks)[middle]):.0f})")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())
