"""Quick planner comparison, side by side in one process (warm, no margins).

Run:  python tools/eval_planners.py MODEL DATA [--limit N] [--planners kg-b kg-hybrid ...]
        [--option targets=fixed] [--time 0.2] [--backend pybullet]
      python tools/eval_planners.py MODEL --fresh WS.yaml ... --per 25 [--allow-trivial] [--seed 0] [--queries task]
      python tools/eval_planners.py MODEL DATA --split all --families   (every problem; success per scene family)

With DATA: the dataset's test split (``--limit`` spread over the workspaces). With
``--fresh``: the ``--per`` seeded reachable pairs per workspace that ``kgp bench -w`` plans
(``kgp.bench.problems.fresh_problems``; ``--allow-trivial`` keeps pairs joined by a valid
straight motion, the paper's protocol as far as it is described).

Prints per planner: success, median / p95 / max planning time, mean flange path cost,
the cost ratio to the oracle's stored path on the problems that planner and the oracle
solved, the same ratio on the problems every planner of the run (and the oracle) solved,
network calls and repaired steps per query. Every solved path was re-validated end to end
by the planner (``kgp.contract.result.settle``). Used for docs/results.md; `kgp bench` is the
full protocol.
"""

from __future__ import annotations

import argparse
import inspect
import math
import re
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.oracle.dataset import read_dataset
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner, needs_model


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


def _checker(workspace, backend: str | None) -> CollisionChecker:
    if backend is None:
        return CollisionChecker(workspace)
    if "backend" not in inspect.signature(CollisionChecker).parameters:
        raise SystemExit("this kgp's CollisionChecker has no backend choice")
    return CollisionChecker(workspace, backend=backend)


def dataset_queries(path: str, limit: int, split: str = "test"):
    """(workspaces, [(workspace name, start, goal, oracle cost or NaN)]) of the split (test, train or all), spread over
    workspaces."""
    data = read_dataset(path)
    test = np.flatnonzero(data.split == split) if split != "all" else np.arange(len(data))
    by_ws: dict[str, list[int]] = {}
    for p in test:
        by_ws.setdefault(str(data.workspace[p]), []).append(int(p))
    picks: list[int] = []
    while len(picks) < min(limit, len(test)):
        for name in list(by_ws):
            if by_ws[name] and len(picks) < limit:
                picks.append(by_ws[name].pop(0))
    queries = [(str(data.workspace[p]), data.start[p], data.goal[p],
                float(data.cost_ee_m[p]) if data.status[p] == "solved" else math.nan) for p in picks]
    return dict(data.workspaces), queries


def fresh_queries(paths: list[str], per: int, seed: int, allow_trivial: bool, backend: str | None, queries: str = "uniform"):
    """The problems ``kgp bench -w PATHS --per PER --seed SEED --queries QUERIES`` plans (with ``allow_trivial``: trivial
    pairs kept)."""
    from kgp.bench.problems import fresh_problems
    from kgp.world.workspace import load_workspace

    scenes = [load_workspace(path) for path in paths]
    extra = {} if backend is None else {"backend": backend}
    problems = fresh_problems(scenes, per, seed=seed, allow_trivial=allow_trivial, queries=queries, **extra)
    return problems.workspaces, [(p.workspace, p.start, p.goal, math.nan) for p in problems.problems]


def _per_family(results, queries) -> str:
    """Success per family (a workspace name without its trailing ``-SEED``), refused problems left out."""
    families: dict[str, list[bool]] = {}
    for r, q in zip(results, queries):
        if r.status != "refused":
            families.setdefault(q[0].rsplit("-", 1)[0], []).append(r.success)
    return ", ".join(f"{f} {np.mean(v):.1%} ({sum(v)}/{len(v)})" for f, v in families.items())


def _reasons(results, queries) -> str:
    """Failed queries' reasons (step numbers left out) counted per family, with the mean network calls at failure."""
    counts: dict[tuple[str, str], list[int]] = {}
    for result, query in zip(results, queries):
        if result.success or result.status == "refused":
            continue
        family = query[0].rsplit("-", 1)[0] if query[0].rsplit("-", 1)[-1].isdigit() else query[0]
        reason = re.sub(r"\d+", "N", result.reason or str(result.status))
        counts.setdefault((family, reason), []).append(result.network_calls)
    return "\n".join(f"             {family:12s} {len(calls):4d}  {reason} (calls {np.mean(calls):.1f})"
                     for (family, reason), calls in sorted(counts.items()))


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("model")
    parser.add_argument("data", nargs="?")
    parser.add_argument("--limit", type=int, default=100)
    parser.add_argument("--split", default="test", choices=["test", "train", "all"], help="DATA's problems to plan")
    parser.add_argument("--families", action="store_true",
                        help="also print success per scene family (workspace names without their trailing -SEED)")
    parser.add_argument("--fresh", nargs="+", help="workspace YAML files: fresh seeded problems instead of DATA")
    parser.add_argument("--per", type=int, default=25)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--allow-trivial", action="store_true")
    parser.add_argument("--queries", default="uniform", choices=["uniform", "task", "mixed"], help="with --fresh")
    parser.add_argument("--planners", nargs="+", default=["kg-b-paper", "kg-b", "kg-a", "kg-hybrid"])
    parser.add_argument("--option", action="append", default=[], help="KEY=VALUE for the neural planners")
    parser.add_argument("--time", type=float, default=0.2)
    parser.add_argument("--backend", default=None, help="collision backend (default: the checker's default)")
    parser.add_argument("--reasons", action="store_true", help="also print why the failed queries failed, per family")
    args = parser.parse_args()
    options = {}
    for item in args.option:
        key, value = item.split("=", 1)
        options[key] = _value(value)
    model = resolve_model(args.model, "ur5e")
    if args.fresh:
        workspaces, queries = fresh_queries(args.fresh, args.per, args.seed, args.allow_trivial, args.backend, args.queries)
    else:
        workspaces, queries = dataset_queries(args.data, args.limit, args.split)
    checkers = {name: _checker(w, args.backend) for name, w in workspaces.items()}
    backend = getattr(next(iter(checkers.values())), "backend", "pybullet")
    trivial = sum(checkers[w].is_motion_valid(a, b) for w, a, b, _ in queries)
    print(f"{len(queries)} problems ({trivial} trivial), time limit {args.time} s, backend {backend}, options {options}",
          flush=True)
    results = {}
    for name in args.planners:
        planner = make_planner(name, model=model, **(options if needs_model(name) else {}))
        w, a, b, _ = queries[0]
        planner.plan(checkers[w], a, b, time_limit=args.time)  # warm: compiled kernels, caches
        t0 = time.perf_counter()
        results[name] = [planner.plan(checkers[w], a, b, time_limit=args.time) for w, a, b, _ in queries]
        wall = time.perf_counter() - t0
        # a refused query (an endpoint in collision under this checker) has no answer: counted apart
        refused = sum(r.status == "refused" for r in results[name])
        rows = [r for r in results[name] if r.status != "refused"]
        times = np.array([r.planning_time_s for r in rows]) * 1000
        ok = [r for r in rows if r.success]
        both = [(r, q[3]) for r, q in zip(results[name], queries) if r.success and not math.isnan(q[3])]
        ratio = np.mean([r.ee_path_length_m / cost for r, cost in both]) if both else math.nan
        print(f"{name:12s} success {len(ok)}/{len(rows)} ({len(ok) / len(rows):.1%}) | time median {np.median(times):.1f} ms "
              f"p95 {np.percentile(times, 95):.1f} ms max {times.max():.0f} ms | cost {np.mean([r.ee_path_length_m for r in ok]):.3f} m "
              f"| cost/oracle {ratio:.3f} on {len(both)} | calls {np.mean([r.network_calls for r in rows]):.1f} "
              f"| repaired steps {np.mean([r.repair_rounds for r in rows]):.2f} | refused {refused} | wall {wall:.1f} s", flush=True)
        if len(workspaces) > 1:
            per = {w: [r.success for r, q in zip(results[name], queries) if q[0] == w and r.status != "refused"]
                   for w in workspaces}
            if args.families:
                print("             per family: " + _per_family(results[name], queries), flush=True)
            if args.reasons:
                print(_reasons(results[name], queries), flush=True)
            else:
                print("             per workspace: " + ", ".join(f"{w} {np.mean(v):.1%} ({sum(v)}/{len(v)})" for w, v in per.items()),
                      flush=True)
    common = [i for i, q in enumerate(queries) if not math.isnan(q[3]) and all(results[n][i].success for n in results)]
    if common:
        cells = [f"{n} {np.mean([results[n][i].ee_path_length_m / queries[i][3] for i in common]):.3f}" for n in results]
        print(f"cost / oracle on the {len(common)} problems every planner and the oracle solved: " + ", ".join(cells))
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
