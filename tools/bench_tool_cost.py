"""What a tool costs the fast backend (docs/robot.md, "Tools"): states per second bare and with shipped tools.

    python tools/bench_tool_cost.py [WORKSPACE.yaml] [--repeats 7]

One thread; the checkers of the same workspace (bare, the open 2F-85, the FT 300-sized plate with
it) interleaved in every repetition: 20,000 uniform states in one ``is_valid_batch``, 3,000 single
``is_valid`` calls, 500 ``is_motion_valid`` calls. Medians and the range over the repetitions.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from importlib import resources

import numpy as np

from kgp.collision import CollisionChecker
from kgp.geometry.scene import set_threads
from kgp.world.tool import get_tool
from kgp.world.workspace import load_workspace

TOOLS = (None, "robotiq-2f85-open", "ft300-2f85-open")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("workspace", nargs="?", default=str(resources.files("kgp") / "assets" / "workspaces" / "train" / "ws01.yaml"))
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    set_threads(1)
    workspace = load_workspace(args.workspace)
    checkers = {t: CollisionChecker(dataclasses.replace(workspace, tool=None if t is None else get_tool(t))).warm_up() for t in TOOLS}
    qs = checkers[None].robot.sample(np.random.default_rng(0), 20000)
    rates = {t: {"batch": [], "one": [], "motion": []} for t in TOOLS}
    for _ in range(args.repeats):
        for tool, checker in checkers.items():
            start = time.perf_counter()
            checker.is_valid_batch(qs)
            rates[tool]["batch"].append(len(qs) / (time.perf_counter() - start))
            start = time.perf_counter()
            for q in qs[:3000]:
                checker.is_valid(q)
            rates[tool]["one"].append(3000 / (time.perf_counter() - start))
            start = time.perf_counter()
            for a, b in zip(qs[:500], qs[500:1000]):
                checker.is_motion_valid(a, b)
            rates[tool]["motion"].append(500 / (time.perf_counter() - start))
    for tool in TOOLS:
        r = rates[tool]
        print(f"{str(tool):18s} batch {np.median(r['batch']) / 1e6:.3f} M/s [{min(r['batch']) / 1e6:.3f}-{max(r['batch']) / 1e6:.3f}]  "
              f"is_valid {np.median(r['one']) / 1e3:.0f} k/s [{min(r['one']) / 1e3:.0f}-{max(r['one']) / 1e3:.0f}]  "
              f"motions {np.median(r['motion']):.0f}/s [{min(r['motion']):.0f}-{max(r['motion']):.0f}]  "
              f"free {checkers[tool].is_valid_batch(qs).mean():.3f}")


if __name__ == "__main__":
    main()
