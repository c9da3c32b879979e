"""OMPL's RRTConnect against rrtconnect-fast on the same problems, interleaved in one process.

Run:  python tools/bench_rrtconnect.py [--data data/oracle-800.h5] [--limit 960] [--time 1.0] [--simplify]
      python tools/bench_rrtconnect.py --fresh workspaces/unseen/*.yaml [--per 40] [--seed 0]
      [--planners rrtconnect rrtconnect-fast ...]   (NAME[:KEY=VALUE,...], e.g. kg-hybrid kg-hybrid:gap=fast)

Problems: the dataset's test split (``--limit`` spread over its workspaces, as tools/eval_planners.py
picks them), or the seeded reachable pairs ``kgp bench -w`` plans (``--fresh``). On every problem each
planner runs once with the same seed, the order alternating from problem to problem, so both see
the same machine load (the first planner is the reference of the ratios). ``--simplify``: every planner shortens its path (OMPL's simplifier; kgp's
contraction and shortcuts for rrtconnect-fast). Every solved path was re-validated end to end
(``settle``). Prints success, planning time median / p95, the ratio of the medians and the median of
the per-problem time ratios, joint-space and flange path lengths, checks per query and the load average.

Two clocks: *planning* is each planner's ``planning_time_s`` (OMPL's: its solve and simplification, as
``kgp.contract.ompl`` measures them; the compiled planners': the whole query from ``plan_query``'s start, their
setup and the ends' checks included); *call* is the wall time of the whole ``plan()`` call less its final
``settle()`` (the re-validation and the path's costs, the same work for every planner), measured here the same
way for every planner: OMPL's space setup, ``query_problem`` and path copy count there.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import kgp.contract.query as query  # the tool times the one call site of settle
from kgp.collision import CollisionChecker
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner, needs_model

sys.path.insert(0, os.path.dirname(__file__))
from eval_planners import _value, dataset_queries, fresh_queries  # the same problems as that tool


def _planner(spec: str, simplify: bool, model):
    """``NAME[:KEY=VALUE,...]`` -> the planner (a neural one with ``model``, an OMPL-like one with ``simplify``)."""
    name, _, rest = spec.partition(":")
    options = {key: _value(value) for key, value in (pair.split("=", 1) for pair in rest.split(",") if pair)}
    if needs_model(name):
        return make_planner(name, model=model, **options)
    return make_planner(name, simplify=simplify, **options)


class _SettleClock:
    """The seconds the last ``settle()`` of a ``plan()`` call took (the outer one: a planner that plans its gaps with
    another planner settles those first), patched into :mod:`kgp.contract.query` while the tool runs."""

    def __init__(self) -> None:
        self.last, self._settle = 0.0, query.settle
        query.settle = self._timed

    def _timed(self, *args, **options):
        began = time.perf_counter()
        try:
            return self._settle(*args, **options)
        finally:
            self.last = time.perf_counter() - began


def _summary(name: str, rows: list, base: list | None, calls: dict) -> str:
    runs = [r for r in rows if r.status != "refused"]
    ok = [r for r in runs if r.success]
    times = np.array([r.planning_time_s for r in runs]) * 1000
    joint = np.array([r.joint_path_length_rad for r in ok])
    flange = np.array([r.ee_path_length_m for r in ok])
    text = (f"| {name} | {len(ok)}/{len(runs)} ({len(ok) / max(1, len(runs)):.1%}) | {np.median(times):.3f} | "
            f"{np.percentile(times, 95):.3f} | {np.median(joint):.2f} / {np.mean(joint):.2f} | "
            f"{np.median(flange):.2f} / {np.mean(flange):.2f} | {np.median([r.collision_checks for r in runs]):.0f} |")
    call = np.median([t for r, t in zip(rows, calls[name]) if r.status != "refused"]) * 1000
    text += f" {call:.3f} |"
    if base is not None:
        pairs = [(b.planning_time_s, r.planning_time_s) for b, r in zip(base, rows) if b.status != "refused"]
        ratio = np.median([b / r for b, r in pairs if r > 0])
        reference = np.median([b.planning_time_s for b in base if b.status != "refused"]) * 1000
        base_call = np.median([t for b, t in zip(base, calls["__base__"]) if b.status != "refused"]) * 1000
        text += f" {reference / np.median(times):.1f}x | {ratio:.1f}x | {base_call / call:.1f}x |"
    else:
        text += " | | |"
    return text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/oracle-800.h5")
    parser.add_argument("--limit", type=int, default=960)
    parser.add_argument("--fresh", nargs="+", help="workspace YAML files: fresh seeded problems instead of --data")
    parser.add_argument("--per", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time", type=float, default=1.0, help="time limit per query [s]")
    parser.add_argument("--simplify", action="store_true")
    parser.add_argument("--planners", nargs="+", default=["rrtconnect", "rrtconnect-fast"],
                        help="NAME[:KEY=VALUE,...] each, e.g. kg-hybrid:gap=fast; the first is the reference")
    parser.add_argument("--model", default=None, help="checkpoint of the neural planners (default: the shipped one)")
    args = parser.parse_args()
    if args.fresh:
        workspaces, queries = fresh_queries(args.fresh, args.per, args.seed, False, None)
    else:
        workspaces, queries = dataset_queries(args.data, args.limit)
    checkers = {name: CollisionChecker(w).warm_up() for name, w in workspaces.items()}
    model = resolve_model(args.model, "ur5e") if any(needs_model(spec.partition(":")[0]) for spec in args.planners) else None
    planners = {spec: _planner(spec, args.simplify, model) for spec in args.planners}
    w, a, b, _ = queries[0]
    for planner in planners.values():  # warm: OMPL, compiled kernels
        planner.plan(checkers[w], a, b, time_limit=args.time, seed=0)
    load = os.getloadavg()
    began = time.perf_counter()
    results: dict[str, list] = {n: [] for n in planners}
    calls: dict[str, list] = {n: [] for n in planners}
    clock = _SettleClock()
    for k, (w, a, b, _) in enumerate(queries):
        names = list(planners) if k % 2 == 0 else list(planners)[::-1]
        for name in names:
            called = time.perf_counter()
            results[name].append(planners[name].plan(checkers[w], a, b, time_limit=args.time, seed=args.seed + k))
            calls[name].append(time.perf_counter() - called - clock.last)
    wall = time.perf_counter() - began
    source = f"--fresh {' '.join(args.fresh)} --per {args.per}" if args.fresh else f"{args.data} test split"
    print(f"{len(queries)} problems ({source}), time limit {args.time} s, simplify {args.simplify}, {wall:.0f} s; "
          f"load average {load[0]:.2f} before, {os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores)")
    print("| planner | success | median [ms] | p95 [ms] | joint length median / mean [rad] | flange length median / mean [m] "
          "| checks (median) | call median [ms] | ratio of medians | median per-problem ratio | ratio of call medians |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    base = results[args.planners[0]]
    calls["__base__"] = calls[args.planners[0]]
    for name, rows in results.items():
        print(_summary(name, rows, None if rows is base else base, calls))
    both = [(x, y) for x, y in zip(base, results[args.planners[-1]]) if x.success and y.success]
    if both:
        ratio = np.median([y.joint_path_length_rad / x.joint_path_length_rad for x, y in both])
        print(f"joint length {args.planners[-1]} / {args.planners[0]} on the {len(both)} problems both solved: median {ratio:.3f}")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())
