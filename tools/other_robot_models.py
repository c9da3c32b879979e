"""A model trained for another robot beside the OMPL baselines, on the queries of tools/other_robot_baselines.py.

Each shipped unseen workspace (src/kgp/assets/workspaces/unseen/*.yaml) with its robot replaced by the
model's; per workspace ``--per`` seeded queries as ``kgp plan`` draws them; every row plans every query.
The neural rows are ``kg-b-paper`` (the paper's Algorithm 1, no repair), ``kg-b`` (with the repair step),
``kg-hybrid`` with its repair step off (``repair=False``) and ``kg-hybrid`` as the registry makes it (with
repair); the repair uses the model's robot's own collision spheres (kgp.learning.clearance.sphere_model).
Prints a markdown table: success, wall time per query (median and p95), flange path length (median
over the solved ones), the network calls and the repaired steps (median).

    python tools/other_robot_models.py --model runs/ur5/best.pt --per 10 --time 1.0
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from kgp.collision import CollisionChecker
from kgp.model import load_checkpoint
from kgp.planner.models import model_file, resolve_model
from kgp.planner.registry import make_planner
from kgp.world.workspace import load_workspace

sys.path.insert(0, str(Path(__file__).resolve().parent))
from other_robot_baselines import UNSEEN, queries  # the same queries as the baselines' table

#: The rows: (label, registry name, options).
ROWS = (("rrtconnect", "rrtconnect", {}), ("kg-b-paper", "kg-b-paper", {}), ("kg-b", "kg-b", {}),
        ("kg-hybrid (no repair)", "kg-hybrid", {"repair": False}), ("kg-hybrid", "kg-hybrid", {}))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, help="a checkpoint or a shipped model's name; its robot is the one planned for")
    parser.add_argument("--per", type=int, default=10)
    parser.add_argument("--time", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    robot = load_checkpoint(model_file(args.model), robot=None)["robot"]
    network = resolve_model(args.model, robot)
    rows = ROWS
    results: dict[str, list] = {label: [] for label, _, _ in rows}
    for index, path in enumerate(sorted(UNSEEN.glob("*.yaml"))):
        workspace = dataclasses.replace(load_workspace(path), robot=robot)
        with CollisionChecker(workspace) as checker:
            for number, (start, goal) in enumerate(queries(checker, args.per, args.seed + index)):
                for label, name, options in rows:
                    planner = make_planner(name, model=network if name.startswith("kg") else None, **options)
                    began = time.perf_counter()
                    result = planner.plan(checker, start, goal, time_limit=args.time, seed=args.seed + number)
                    elapsed = time.perf_counter() - began
                    if result.success:  # every solved path is re-validated here too, not only by the planner
                        assert checker.is_path_valid(result.waypoints), (label, path.name, number)
                    results[label].append((result.success, elapsed, result.ee_path_length_m, result.network_calls,
                                           result.repair_rounds))
    print(f"robot {robot}, model {args.model}")
    print("| planner | solved | time median [s] (p95) | flange path median [m] | network calls median | repaired steps median |")
    print("|---|---|---|---|---|---|")
    for label, rows in results.items():
        solved = [r for r in rows if r[0]]
        times = np.array([r[1] for r in rows])
        cost = np.median([r[2] for r in solved]) if solved else float("nan")
        calls, repaired = np.median([r[3] for r in rows]), np.median([r[4] for r in rows])
        print(f"| {label} | {len(solved)}/{len(rows)} | {np.median(times):.3f} ({np.percentile(times, 95):.3f}) | {cost:.3f} "
              f"| {calls:.0f} | {repaired:.0f} |")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
