"""The planners with and without a tool in their checks, on the same queries (docs/robot.md, "Tools").

    python tools/tool_planning.py [--tool robotiq-2f85-open] [--per 30] [--time 0.2]

For each shipped unseen workspace, ``--per`` seeded queries valid and non-trivial with the tool
(both ends in the largest component of a 400-node roadmap built with the tool). kg-b and
kg-hybrid (the default model, kg-general) and OMPL's RRTConnect plan each twice: with the bare
arm in their checks, and with the tool; every path is then judged with the tool.
"""

from __future__ import annotations

import argparse
import dataclasses
from importlib import resources

import numpy as np

from kgp.collision import CollisionChecker
from kgp.geometry.scene import set_threads
from kgp.model.checkpoint import load_model
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.tool import get_tool
from kgp.world.workspace import load_workspace


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tool", default="robotiq-2f85-open")
    parser.add_argument("--per", type=int, default=30)
    parser.add_argument("--time", type=float, default=0.2)
    args = parser.parse_args()
    set_threads(1)
    rows = run(args.tool, args.per, args.time)
    total = 3 * args.per
    for (pname, label), v in rows.items():
        print(f"{pname:11s} checks {label}: solved (own checker) {sum(o for _, o, _ in v)}/{total}, valid with the tool "
              f"{sum(o for o, _, _ in v)}/{total}, median time per workspace {[round(t * 1000, 1) for _, _, t in v]} ms")


def run(tool_name: str, per: int, time_limit: float) -> dict:
    """(planner, 'bare' or 'tool') -> per workspace (valid with the tool, valid for its own checker, median time [s])."""
    model = load_model(resources.files("kgp") / "assets" / "models" / "kg-general.pt", "ur5e")
    planners = {name: make_planner(name, model=model) if name.startswith("kg") else make_planner(name)
                for name in ("kg-b", "kg-hybrid", "rrtconnect")}
    rows = {}
    for name in ("a", "b", "c"):
        bare_ws = load_workspace(resources.files("kgp") / "assets" / "workspaces" / "unseen" / f"{name}.yaml")
        tool_ws = dataclasses.replace(bare_ws, tool=get_tool(tool_name))
        bare, armed = CollisionChecker(bare_ws).warm_up(), CollisionChecker(tool_ws).warm_up()
        rng = np.random.default_rng(7)
        roadmap = Roadmap(armed, RoadmapConfig(nodes=400, seed=7))
        queries = [random_query(armed, rng, roadmap=roadmap) for _ in range(per)]
        for label, checker in (("bare", bare), ("tool", armed)):
            for pname, planner in planners.items():
                ok, own, times = 0, 0, []
                for i, (start, goal) in enumerate(queries):
                    result = planner.plan(checker, start, goal, time_limit=time_limit, seed=i)
                    ok += result.success and armed.is_path_valid(result.waypoints)  # judged with the tool either way
                    own += result.success and checker.is_path_valid(result.waypoints)
                    times.append(result.planning_time_s)
                rows.setdefault((pname, label), []).append((ok, own, float(np.median(times))))
    return rows


if __name__ == "__main__":
    main()
