"""Quick planner comparison on a dataset's test split (one process, warm, no margins).

Run:  python tools/eval_planners.py MODEL DATA [--limit N] [--planners kg-b kg-hybrid ...]
        [--option targets=fixed] [--time 2]
Prints success, median / p95 planning time and mean flange path cost per planner,
and the cost ratio to the oracle's stored path on the problems both solved.
Used for the design choices in docs/results.md; `kgp bench` is the full protocol.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.oracle.dataset import read_dataset
from kgp.planner.base import make_planner
from kgp.planner.models import resolve_model


def _value(text: str):
    """An --option value: true/false, an int, a float, else the string."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("model")
    parser.add_argument("data")
    parser.add_argument("--limit", type=int, default=100)
    parser.add_argument("--planners", nargs="+", default=["kg-b", "kg-b-lsc", "kg-hybrid", "kg-a"])
    parser.add_argument("--option", action="append", default=[], help="KEY=VALUE for the neural planners")
    parser.add_argument("--time", type=float, default=2.0)
    args = parser.parse_args()
    options = {}
    for item in args.option:
        key, value = item.split("=", 1)
        options[key] = _value(value)
    model = resolve_model(args.model)
    data = read_dataset(args.data)
    test = np.flatnonzero(data.split == "test")
    # spread the limit over the workspaces
    by_ws: dict[str, list[int]] = {}
    for p in test:
        by_ws.setdefault(str(data.workspace[p]), []).append(int(p))
    picks = []
    while len(picks) < min(args.limit, len(test)):
        for name in list(by_ws):
            if by_ws[name] and len(picks) < args.limit:
                picks.append(by_ws[name].pop(0))
    checkers = {name: CollisionChecker(w) for name, w in data.workspaces.items()}
    for name in args.planners:
        planner = make_planner(name, model=model, **(options if name.startswith("kg") else {}))
        first = picks[0]
        planner.plan(checkers[str(data.workspace[first])], data.start[first], data.goal[first], time_limit=args.time)
        rows = []
        t0 = time.perf_counter()
        for p in picks:
            r = planner.plan(checkers[str(data.workspace[p])], data.start[p], data.goal[p], time_limit=args.time)
            rows.append((p, r))
        wall = time.perf_counter() - t0
        times = np.array([r.planning_time_s for _, r in rows]) * 1000
        ok = [(p, r) for p, r in rows if r.success]
        both = [(p, r) for p, r in ok if data.status[p] == "solved"]
        ratio = np.mean([r.ee_path_length_m / data.cost_ee_m[p] for p, r in both]) if both else float("nan")
        print(f"{name:10s} {options if name.startswith('kg') else ''} success {len(ok)}/{len(rows)} ({len(ok)/len(rows):.1%}) "
              f"time median {np.median(times):.1f} ms p95 {np.percentile(times, 95):.1f} ms | cost {np.mean([r.ee_path_length_m for _, r in ok]):.3f} m "
              f"| cost/oracle {ratio:.3f} on {len(both)} | calls {np.mean([r.network_calls for _, r in rows]):.1f} "
              f"| repairs {np.mean([r.repair_rounds for _, r in rows]):.2f} | wall {wall:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
