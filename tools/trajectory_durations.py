"""Measure timed-trajectory durations against the time-optimal stop-at-each-waypoint bound.

    python tools/trajectory_durations.py --queries 40 --planners kg-b,kg-hybrid,rrtconnect

Plans seeded random queries on the shipped training workspaces, times every solved path
at 500 Hz with the UR5e limits (no jerk limit, and jerk 1000 rad/s^3), and prints the
duration / optimum ratios (median, min-max) per planner. See docs/formats.md.
"""

from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path

import numpy as np

from kgp.collision import CollisionChecker
from kgp.planner.models import resolve_model
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner, needs_model
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.trajectory import Limits, time_parameterise
from kgp.world.workspace import load_workspace


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("--queries", type=int, default=40, help="queries per workspace")
    parser.add_argument("--workspaces", type=int, default=3)
    parser.add_argument("--planners", default="kg-b,kg-hybrid,rrtconnect")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    folder = Path(str(resources.files("kgp") / "assets" / "workspaces" / "train"))
    files = sorted(folder.glob("*.yaml"))[: args.workspaces]
    names = args.planners.split(",")
    network = resolve_model(None, "ur5e") if any(needs_model(n) for n in names) else None
    planners = {n: make_planner(n, model=network) for n in names}
    variants = {"no jerk limit": Limits.ur5e(), "jerk 1000": Limits.ur5e(jerk=1000.0), "jerk 100": Limits.ur5e(jerk=100.0)}
    ratios = {(n, v): [] for n in names for v in variants}
    stops = {n: [] for n in names}
    durations = {n: [] for n in names}
    rng = np.random.default_rng(args.seed)
    for path in files:
        with CollisionChecker(load_workspace(path)) as checker:
            roadmap = Roadmap(checker, RoadmapConfig(nodes=600, seed=args.seed))
            for _ in range(args.queries):
                start, goal = random_query(checker, rng, roadmap=roadmap)
                for name, planner in planners.items():
                    result = planner.plan(checker, start, goal, time_limit=2.0, seed=args.seed)
                    if not result.success:
                        continue
                    for variant, limits in variants.items():
                        trajectory = time_parameterise(result.waypoints, limits, 500.0)
                        ratios[(name, variant)].append(trajectory.duration_ratio)
                        if variant == "no jerk limit":
                            stops[name].append(len(trajectory.waypoints))
                            durations[name].append(trajectory.duration_s)
    print(f"{len(files)} workspaces x {args.queries} queries, 500 Hz, v = pi rad/s, a = 5 rad/s^2")
    print("| planner | paths | waypoints (median) | duration [s] (median, min-max) | variant | ratio median | ratio min-max |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        for variant in variants:
            r = np.array(ratios[(name, variant)])
            if not len(r):
                continue
            d = np.array(durations[name])
            print(f"| {name} | {len(r)} | {np.median(stops[name]):.0f} | {np.median(d):.2f} ({d.min():.2f}-{d.max():.2f}) "
                  f"| {variant} | {np.median(r):.4f} | {r.min():.4f}-{r.max():.4f} |")
    return 0


if __name__ == "__main__":
    import os
    import sys

    code = main()
    sys.stdout.flush()
    os._exit(code)  # skip OMPL's nanobind "leaked ..." lines at interpreter exit
