"""OMPL baselines for another robot beside the UR5e, on the same generated workspaces.

Each shipped unseen workspace (src/kgp/assets/workspaces/unseen/*.yaml) is planned in
with its robot replaced; per workspace, ``--per`` seeded queries as ``kgp plan`` draws them (both ends in the
largest component of a 600-node roadmap of the free space, the straight motion invalid). Prints a markdown table: success, wall time per query
(median and p95) and the flange path length (median over the solved ones).

    python tools/other_robot_baselines.py --robots ur5e ur5 --per 20 --time 1.0
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from kgp.collision import CollisionChecker
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.workspace import load_workspace

UNSEEN = Path(__file__).resolve().parents[1] / "src" / "kgp" / "assets" / "workspaces" / "unseen"


def queries(checker: CollisionChecker, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` pairs in the largest component of the free space (kgp plan's random queries)."""
    rng = np.random.default_rng(seed)
    roadmap = Roadmap(checker, RoadmapConfig(nodes=600, seed=seed))
    return [random_query(checker, rng, roadmap=roadmap) for _ in range(count)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["ur5e", "ur5"])
    parser.add_argument("--planners", nargs="+", default=["rrtconnect", "rrt", "bitstar"])
    parser.add_argument("--per", type=int, default=20)
    parser.add_argument("--time", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| robot | planner | solved | time median [s] (p95) | flange path median [m] |")
    print("|---|---|---|---|---|")
    for robot in args.robots:
        results: dict[str, list] = {name: [] for name in args.planners}
        for index, path in enumerate(sorted(UNSEEN.glob("*.yaml"))):
            workspace = dataclasses.replace(load_workspace(path), robot=robot)
            with CollisionChecker(workspace) as checker:
                for number, (start, goal) in enumerate(queries(checker, args.per, args.seed + index)):
                    for name in args.planners:
                        began = time.perf_counter()
                        result = make_planner(name).plan(checker, start, goal, time_limit=args.time, seed=args.seed + number)
                        results[name].append((result.success, time.perf_counter() - began, result.ee_path_length_m))
        for name, rows in results.items():
            solved = [r for r in rows if r[0]]
            times = np.array([r[1] for r in rows])
            cost = np.median([r[2] for r in solved]) if solved else float("nan")
            print(f"| {robot} | {name} | {len(solved)}/{len(rows)} | {np.median(times):.3f} ({np.percentile(times, 95):.3f}) | {cost:.3f} |")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
