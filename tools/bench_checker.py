"""Measure the pybullet checker's throughput on the shipped workspaces.

Run:  python tools/bench_checker.py [--repeats 5] [--n 2000]
Prints the median and spread (min-max) of single-state checks per second
(uniform random states) and of states per second inside motion checks.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.workspace import load_workspace
from kgp.robot import UR5E
from importlib import resources


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--n", type=int, default=2000)
    args = parser.parse_args()
    folder = resources.files("kgp") / "assets" / "workspaces" / "train"
    workspace = load_workspace(str(folder / "ws01.yaml"))
    rng = np.random.default_rng(0)
    with CollisionChecker(workspace) as checker:
        states, motions = [], []
        for _ in range(args.repeats):
            qs = UR5E.sample(rng, args.n)
            t0 = time.perf_counter()
            checker.is_valid_batch(qs)
            states.append(args.n / (time.perf_counter() - t0))
            free = qs[checker.is_valid_batch(qs)]
            before, t0 = checker.checks, time.perf_counter()
            for a, b in zip(free[:-1:2], free[1::2]):
                checker.is_motion_valid(a, b)
            motions.append((checker.checks - before) / (time.perf_counter() - t0))
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    for label, values in (("single states", states), ("states in motion checks", motions)):
        print(f"{label}: median {statistics.median(values):,.0f}/s (min {min(values):,.0f}, max {max(values):,.0f}) over {args.repeats} runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
