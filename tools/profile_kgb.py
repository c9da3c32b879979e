"""Where a kg-b query's time goes, stage by stage, and the arithmetic floor of the same query.

Run:  python tools/profile_kgb.py [--data data/oracle-800.h5] [--limit 240] [--time 0.2] [--model M]
        [--planner kg-b] [--repeat 1]

Method: the dataset's hard test problems (tools/eval_planners.py's selection), each planned once (warm:
kernels loaded, one query before timing). Every stage is wrapped with a ``time.perf_counter`` timer
that keeps *exclusive* time (a stage's own time minus the wrapped stages it calls), so the columns add
up to the planning time:

- ``forward``: ``model.predict`` (the network: Python around the kernel and the kernel,
  ``kgp.model.inference._forward``, timed apart as ``forward kernel``);
- ``state checks`` / ``motion checks``: ``CollisionChecker.is_valid`` / ``is_motion_valid`` (and their
  batches) made by the planner's feasibility test (``kgp.planner.kg._feasible``), the refusal test and
  the straight start-goal motion (``_solve``, before the search);
- ``connection``: ``is_motion_valid`` called by the loop itself (the two frontiers joined);
- ``repair``: ``_repair``'s Python (the projection's steps), ``repair gradient`` its penalty-and-gradient calls
  (``Projector.penalty_and_gradient``: a kernel and the numpy around it), ``repair checks`` its checks;
- ``shortening``: ``_shorten``'s Python (contraction, shortcuts), ``shortening checks`` their checks;
- ``loop``: what is left of ``plan``: the planner's Python per step (stacking, the time test, list work);
- ``validation``: ``settle()`` re-validating the path, outside the planning time (reported apart).

The floor: per query, network calls x the forward kernel's time (B = 2, measured here in a tight loop)
+ states checked x the checker's time per state inside batched motions (measured here, one call of a
few thousand short motions) + the repair's gradient calls x one call's time (B = 2; numpy included); no
other Python.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import defaultdict

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract import query as planning_query
from kgp.model import inference
from kgp.planner import kg
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner
from kgp.planner.repair import Projector, RepairOptions

sys.path.insert(0, os.path.dirname(__file__))
from eval_planners import dataset_queries  # the same problems as that tool


class Timers:
    """Exclusive wall time per stage: a stack of running timers, a child's time taken off its parent."""

    def __init__(self) -> None:
        self.own: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self.stack: list[list] = []

    def wrap(self, name, function, rename=None):
        def timed(*args, **kwargs):
            label = rename(self) if rename is not None else name
            self.stack.append([label, 0.0])
            began = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                spent = time.perf_counter() - began
                label, children = self.stack.pop()
                self.own[label] += spent - children
                self.calls[label] += 1
                if self.stack:
                    self.stack[-1][1] += spent

        return timed

    def parent(self) -> str:
        return self.stack[-1][0] if self.stack else ""


def _check_stage(kind: str):
    """A check's stage: its caller's (feasibility, refusal; ``repair checks``, ``shortening checks``) or, from the
    loop, the connection."""
    def rename(timers: Timers) -> str:
        parent = timers.parent()
        if parent in ("loop", "kg-plan"):
            return "connection" if kind == "motion checks" else kind
        if parent in ("repair", "shortening"):
            return f"{parent} checks"
        if parent == "validation":
            return parent
        return kind
    return rename


def instrument(timers: Timers, planner, checker_class) -> None:
    """Wrap the stages (module docstring) on the planner's class and the checker's class."""
    planner.__class__._plan = timers.wrap("loop", planner.__class__._plan)
    planner.__class__._repair = timers.wrap("repair", planner.__class__._repair)
    planner.__class__._shorten = timers.wrap("shortening", planner.__class__._shorten)
    planner.__class__._solve = timers.wrap("direct", planner.__class__._solve)
    kg._feasible = timers.wrap("feasibility", kg._feasible)
    # settle(), called by plan_query after the planning time: reported apart
    planning_query.settle = timers.wrap("validation", planning_query.settle)
    Projector.penalty_and_gradient = timers.wrap("repair gradient", Projector.penalty_and_gradient)
    original_predict = planner.model.predict
    planner.model.predict = timers.wrap("forward", original_predict)
    inference._forward = timers.wrap("forward kernel", inference._forward)
    for method, kind in (("is_valid", "state checks"), ("is_valid_batch", "state checks"),
                         ("is_motion_valid", "motion checks"), ("is_motion_valid_batch", "motion checks")):
        setattr(checker_class, method, timers.wrap(kind, getattr(checker_class, method), _check_stage(kind)))


def unit_costs(model, checker: CollisionChecker, repeat: int = 2000) -> dict[str, float]:
    """Seconds per forward pass (B = 2, the kernel alone and ``predict``), per state inside batched motions."""
    rng = np.random.default_rng(0)
    q = checker.robot.sample(rng, 2)
    corners = checker.workspace.corners()
    model.predict(q, q[::-1], corners)
    weights, plan = model._shared.fast(model, corners, None, None, 2, model.weights_version())
    t0 = time.perf_counter()
    for _ in range(repeat):
        inference.forward(weights, plan, q.astype(np.float32), q[::-1].astype(np.float32))
    forward = (time.perf_counter() - t0) / repeat
    states = checker.robot.sample(rng, 4000)
    free = states[checker.is_valid_batch(states)]
    a, b = free[:-1], free[:-1] + 0.05 * (free[1:] - free[:-1])
    before = checker.checks
    t0 = time.perf_counter()
    checker.is_motion_valid_batch(a, b)
    per_state = (time.perf_counter() - t0) / max(1, checker.checks - before)
    projector = Projector(checker, RepairOptions())
    projector.penalty_and_gradient(q)
    t0 = time.perf_counter()
    for _ in range(repeat):
        projector.penalty_and_gradient(q)
    gradient = (time.perf_counter() - t0) / repeat
    return {"forward kernel (B = 2)": forward, "state in batched motions": per_state,
            "repair gradient call (B = 2)": gradient}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/oracle-800.h5")
    parser.add_argument("--limit", type=int, default=240)
    parser.add_argument("--time", type=float, default=0.2)
    parser.add_argument("--model", default=None)
    parser.add_argument("--planner", default="kg-b")
    args = parser.parse_args()
    model = resolve_model(args.model, "ur5e")
    workspaces, queries = dataset_queries(args.data, args.limit)
    checkers = {name: CollisionChecker(w).warm_up() for name, w in workspaces.items()}
    planner = make_planner(args.planner, model=model)
    for w, a, b, _ in queries[:3]:  # warm: kernels, the network's per-workspace plan
        planner.plan(checkers[w], a, b, time_limit=args.time, seed=0)
    # the repair's kernel time per call, before the wrappers
    units = unit_costs(model, checkers[queries[0][0]])
    timers = Timers()
    instrument(timers, planner, CollisionChecker)
    load = os.getloadavg()[0]
    results, began = [], time.perf_counter()
    for k, (w, a, b, _) in enumerate(queries):
        results.append(planner.plan(checkers[w], a, b, time_limit=args.time, seed=k))
    wall = time.perf_counter() - began
    runs = [r for r in results if r.status != "refused"]
    total = sum(r.planning_time_s for r in runs)
    print(f"{len(runs)} queries ({args.planner}, {args.data} test split, {args.time} s), {wall:.1f} s; load average "
          f"{load:.2f} before, {os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores); solved "
          f"{sum(r.success for r in runs)}; planning time median {np.median([r.planning_time_s for r in runs]) * 1e3:.2f} ms, "
          f"mean {total / len(runs) * 1e3:.2f} ms")
    print("| stage | calls / query | mean time / query [us] | share of planning time |")
    print("|---|---|---|---|")
    stages = dict(timers.own)
    wrapped = sum(v for k, v in stages.items() if k != "validation")
    for name, spent in sorted(stages.items(), key=lambda item: -item[1]):  # forward kernel: apart from forward
        print(f"| {name} | {timers.calls[name] / len(runs):.1f} | {spent / len(runs) * 1e6:.0f} | {spent / total:.1%} |")
    print(f"(stages but validation: {wrapped / total:.1%} of the planning time; the timers' own cost is in them; "
          "validation is settle(), after the planning time)")
    calls = np.mean([r.network_calls for r in runs])
    checks = np.mean([r.collision_checks for r in runs])
    rounds = np.mean([r.repair_rounds for r in runs])
    repair_each = stages.get("repair", 0.0) / max(1, timers.calls["repair"])
    gradients = timers.calls["repair gradient"] / len(runs)
    floor = (calls * units["forward kernel (B = 2)"] + checks * units["state in batched motions"]
             + gradients * units["repair gradient call (B = 2)"])
    print(f"per query: {calls:.1f} network calls, {checks:.0f} states checked, {rounds:.2f} repair rounds "
          f"({repair_each * 1e6:.0f} us each, Python included)")
    print("unit costs: " + ", ".join(f"{k} {v * 1e6:.2f} us" for k, v in units.items()))
    print(f"arithmetic floor (no Python): {calls:.1f} x forward + {checks:.0f} x state + {gradients:.1f} x gradient = "
          f"{floor * 1e6:.0f} us; measured mean {total / len(runs) * 1e6:.0f} us ({total / len(runs) / floor:.1f}x the floor)")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())
