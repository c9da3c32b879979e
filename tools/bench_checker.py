"""Measure both collision checker backends side by side, in one run, on one workspace.

Run:  python tools/bench_checker.py [--workspace train/ws01.yaml] [--repeats 5] [--batch 1024]

Rows (each the median and min-max over ``--repeats`` runs, interleaved so that
both backends see the same machine load):
- single states, ``is_valid_batch`` on batches of ``--batch`` uniform states;
- single states, one ``is_valid`` call each (as OMPL's state validity asks);
- states inside motion checks, one ``is_motion_valid`` call per motion (as
  OMPL's motion validator asks), between pairs of free uniform states;
- states inside motion checks, all the motions in one ``is_motion_valid_batch`` call.
The fast backend runs on every numba thread and on one. Then sampled against
certified motion checks (conservative advancement) on the same motions.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from importlib import resources

import numba
import numpy as np

from kgp.collision import CollisionChecker
from kgp.geometry.scene import set_threads
from kgp.world.workspace import load_workspace


def _rate(work, checker) -> tuple[float, float]:
    """Checks per second of wall time and per second of this process's CPU time."""
    before, t0, c0 = checker.checks, time.perf_counter(), time.process_time()
    work()
    checks = checker.checks - before
    return checks / (time.perf_counter() - t0), checks / max(time.process_time() - c0, 1e-9)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", default="train/ws01.yaml", help="a shipped workspace (folder/name)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--batch", type=int, default=1024, help="states per is_valid_batch call")
    parser.add_argument("--batches", type=int, default=40, help="fast backend: batches per run (pybullet: 2)")
    parser.add_argument("--motions", type=int, default=300, help="fast backend: motions per run (pybullet: 60)")
    args = parser.parse_args()
    folder = resources.files("kgp") / "assets" / "workspaces"
    workspace = load_workspace(str(folder / args.workspace))
    rng = np.random.default_rng(0)
    threads = numba.config.NUMBA_NUM_THREADS
    checkers = {"fast": CollisionChecker(workspace), "pybullet": CollisionChecker(workspace, backend="pybullet")}
    pool = checkers["fast"].robot.sample(rng, 200_000)
    free = pool[checkers["fast"].is_valid_batch(pool)]
    checkers["fast"].is_motion_valid_batch(free[:8], free[8:16])  # compile / load the kernels before timing
    rows: dict[str, dict[str, list[float]]] = {}

    def add(row: str, column: str, rates: tuple[float, float]) -> None:
        rows.setdefault(row, {}).setdefault(column, []).append(rates[0])
        rows[row].setdefault(column + ", per CPU-s", []).append(rates[1])

    for _ in range(args.repeats):
        for name, checker in checkers.items():
            fast = name == "fast"
            for used in ((threads, 1) if fast else (None,)):
                column = f"fast, {used} thread{'s' if used > 1 else ''}" if fast else "pybullet"
                if fast:
                    set_threads(used)
                batches = args.batches if fast else 2
                states = pool[rng.integers(len(pool), size=(batches, args.batch))]
                add("single states, batches", column, _rate(lambda: [checker.is_valid_batch(b) for b in states], checker))
                one = pool[rng.integers(len(pool), size=2000 if fast else 500)]
                add("single states, one call each", column, _rate(lambda: [checker.is_valid(q) for q in one], checker))
                count = args.motions if fast else 60
                pick = rng.integers(len(free), size=(count, 2))
                a, b = free[pick[:, 0]], free[pick[:, 1]]
                add("states in motion checks, one call per motion", column,
                    _rate(lambda: [checker.is_motion_valid(x, y) for x, y in zip(a, b)], checker))
                add("states in motion checks, one call for all", column, _rate(lambda: checker.is_motion_valid_batch(a, b), checker))
    set_threads(threads)
    many = f"fast, {threads} threads"
    columns = [many, "fast, 1 thread", "pybullet", "fast, 1 thread, per CPU-s", "pybullet, per CPU-s"]
    print(f"workspace {workspace.name}; {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, numba {numba.__version__} ({numba.threading_layer()}), "
          f"load average {os.getloadavg()[0]:.1f}; median (min - max) of {args.repeats} runs [checks/s]; "
          "per CPU-s: checks per second of this process's CPU time (what a core of its own would give)")
    print("| what | " + " | ".join(columns) + " | fast / pybullet (wall, best fast column) | (CPU) |")
    print("|---|" + "---|" * (len(columns) + 2))
    for row, values in rows.items():
        cells = [f"{statistics.median(values[c]):,.0f} ({min(values[c]):,.0f} - {max(values[c]):,.0f})" for c in columns]
        best = max(statistics.median(values[many]), statistics.median(values["fast, 1 thread"]))
        wall = best / statistics.median(values["pybullet"])
        cpu = statistics.median(values["fast, 1 thread, per CPU-s"]) / statistics.median(values["pybullet, per CPU-s"])
        print(f"| {row} | " + " | ".join(cells) + f" | {wall:.0f}x | {cpu:.0f}x |")
    _motion_checks(workspace, free, rng, args.repeats)
    return 0


def _motion_checks(workspace, free: np.ndarray, rng: np.random.Generator, repeats: int) -> None:
    """Sampled against certified motion checks (fast backend, one thread), all motions in one call."""
    set_threads(1)
    pick = rng.integers(len(free), size=(400, 2))
    a, b = free[pick[:, 0]], free[pick[:, 1]]
    print("\n| motion check (fast, 1 thread, 400 motions between free states, one call) | motions per CPU-s, median "
          "(min - max) | states evaluated per motion | motions found free |\n|---|---|---|---|")
    for mode in ("sampled", "certified"):
        checker = CollisionChecker(workspace, motion_check=mode)
        checker.is_motion_valid_batch(a[:8], b[:8])  # compile / load
        rates, before = [], checker.checks
        for _ in range(repeats):
            c0 = time.process_time()
            ok = checker.is_motion_valid_batch(a, b)
            rates.append(len(a) / max(time.process_time() - c0, 1e-9))
        states = (checker.checks - before) / (repeats * len(a))
        print(f"| {mode} | {statistics.median(rates):,.0f} ({min(rates):,.0f} - {max(rates):,.0f}) | {states:,.0f} | {int(ok.sum())} |")
    set_threads(numba.config.NUMBA_NUM_THREADS)


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
