"""Where an rrtconnect-fast query's time goes, beside OMPL's RRTConnect's, stage by stage, on the same problems.

Run:  python tools/profile_rrtconnect.py [--data data/oracle-800.h5] [--limit 960] [--time 1.0]

On every problem (tools/eval_planners.py's selection), interleaved, the order alternating, the same seed:

- ``rrtconnect-fast``: its ``planning_time_s``; the search kernel called bare on the same problem and seed (its
  arrays made beforehand: the kernel's own time, numba's dispatch of its 28 arguments included); the
  difference is the planner's Python (``plan_query``'s clock, the packed scene, the tables, the arrays, the
  result); the states evaluated, and the kernel's time per state evaluated;
- OMPL's RRTConnect in ``kgp.contract.ompl``'s steps, timed one by one: ``query_problem`` (the ends), the space
  and planner setup (``_prepared``), the solve (what its ``planning_time_s`` counts) and the path's copy.

Medians and means [us]; the load average before and after.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract import ompl
from kgp.contract.result import query_problem
from kgp.planner import rrtconnect as fast
from kgp.planner import rrtconnect_bounds as bounds
from kgp.planner import rrtconnect_kernel as kernel

sys.path.insert(0, os.path.dirname(__file__))
from eval_planners import dataset_queries


def _bare(checker: CollisionChecker, start, goal, seed: int) -> tuple[float, int]:
    """The search kernel's own time [s] for one query (one call: the problems need fewer than a slice) and its count."""
    scene = checker.kernel_scene()
    levers, relative = bounds.levers(checker, scene)
    lower, upper, extent = fast._limits(checker)
    reach = fast.RANGE_SHARE * extent
    nodes, parents = np.empty((2, 16 * fast.ROWS, len(lower))), np.empty((2, 16 * fast.ROWS), dtype=np.int64)
    rng, state = np.array([seed % 2**64], dtype=np.uint64), np.zeros(8, dtype=np.int64)
    start, goal = np.ascontiguousarray(start, dtype=float), np.ascontiguousarray(goal, dtype=float)
    began = time.perf_counter()
    counted, _ = kernel.rrtconnect(start, goal, nodes, parents, rng, state, lower, upper, reach, checker.resolution,
                                   10**9, 0, int(np.ceil(extent / reach)) + 2, levers, relative, *scene)
    return time.perf_counter() - began, int(counted)


def _ompl_stages(checker: CollisionChecker, start, goal, time_limit: float) -> tuple[float, ...]:
    """(query_problem, setup, solve, path copy) [s] of one OMPL RRTConnect query."""
    spec = ompl.get_planner("rrtconnect")
    t0 = time.perf_counter()
    query_problem(checker, start, goal)
    t1 = time.perf_counter()
    bound = ompl._prepared(checker, spec, start, goal, None)
    t2 = time.perf_counter()
    ompl._solve(bound, time_limit, None, True)
    t3 = time.perf_counter()
    if bound.setup.haveSolutionPath():
        ompl._path_array(bound.setup.getSolutionPath(), checker.robot.dof)
    t4 = time.perf_counter()
    bound.deadline = None
    return t1 - t0, t2 - t1, t3 - t2, t4 - t3


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/oracle-800.h5")
    parser.add_argument("--limit", type=int, default=960)
    parser.add_argument("--time", type=float, default=1.0, help="time limit per query [s]")
    args = parser.parse_args()
    workspaces, queries = dataset_queries(args.data, args.limit)
    checkers = {name: CollisionChecker(w).warm_up() for name, w in workspaces.items()}
    planner = fast.FastRRTConnect()
    for name, checker in checkers.items():  # warm: kernels, each workspace's tables, OMPL
        w, a, b, _ = next(q for q in queries if q[0] == name)
        planner.plan(checker, a, b, args.time, 0)
        _ompl_stages(checker, a, b, args.time)
    load = os.getloadavg()
    rows = {key: [] for key in ("fast planning_time_s", "fast kernel (bare)", "fast Python (planning - kernel)",
                                "OMPL query_problem", "OMPL setup (_prepared)", "OMPL solve (its planning_time_s)",
                                "OMPL path copy")}
    evaluated = []
    for k, (w, a, b, _) in enumerate(queries):
        checker = checkers[w]
        if query_problem(checker, a, b):
            continue
        for part in ((0, 1, 2) if k % 2 == 0 else (2, 1, 0)):
            if part == 0:
                planned = planner.plan(checker, a, b, args.time, k).planning_time_s
            elif part == 1:
                bare, count = _bare(checker, a, b, k)
            else:
                stages = _ompl_stages(checker, a, b, args.time)
        for key, value in zip(rows, (planned, bare, planned - bare, *stages)):
            rows[key].append(value * 1e6)
        evaluated.append(count)
    print(f"{len(evaluated)} problems ({args.data} test split), time limit {args.time} s; load average {load[0]:.2f} "
          f"before, {os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores)")
    print("| stage | median [us] | mean [us] |\n|---|---|---|")
    for key, values in rows.items():
        print(f"| {key} | {np.median(values):.1f} | {np.mean(values):.1f} |")
    per_state = np.array(rows["fast kernel (bare)"]) / np.maximum(evaluated, 1)
    print(f"states evaluated per query: median {np.median(evaluated):.0f}, mean {np.mean(evaluated):.0f}; kernel time "
          f"per state evaluated (the call's fixed cost included): median {np.median(per_state):.2f} us")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())
