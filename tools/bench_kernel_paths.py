"""Where the fast checker's time goes per call: the kernel paths side by side, interleaved, on one workspace.

Run:  python tools/bench_kernel_paths.py [--workspace train/ws01.yaml] [--repeats 9]

Rows (median and min - max over ``--repeats`` interleaved runs):
- ns per state of the plain serial kernel against the parallel kernel run in the
  calling thread alone (kgp.geometry.scene._alone), on 50,000 uniform and 50,000
  free states, one numba thread;
- microseconds per ``is_motion_valid`` call (OMPL's motion validator: one motion
  per call) for motions of about 1, 19, 91 and 250 states, with numba's thread
  count at 1 (a pool worker) and at all threads (a main process), and per
  ``is_valid`` call (OMPL's state validity);
- batches of 1,024 uniform states back to back (40 per pass), with one thread and
  with all numba threads: the steady state, which tools/bench_checker.py's short bursts
  between pybullet runs do not reach on a virtual machine whose idle vCPU wakes slowly.
Used for docs/collision.md. ``--calls-only`` runs against an older checkout too
(``PYTHONPATH=OLD/src python tools/bench_kernel_paths.py --calls-only``), for a before/after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from importlib import resources

import numba
import numpy as np

from kgp.collision import CollisionChecker
from kgp.geometry import kernels, scene
from kgp.world.workspace import load_workspace


def _cell(values: list[float], digits: int = 0) -> str:
    return f"{statistics.median(values):.{digits}f} ({min(values):.{digits}f} - {max(values):.{digits}f})"


def _per_state(checker: CollisionChecker, pool: np.ndarray, free: np.ndarray, repeats: int) -> None:
    fast = checker._backend.scene
    arrays = fast._arrays(None)
    print("| states (1 numba thread) | serial kernel [ns/state] | parallel kernel, calling thread alone [ns/state] | ratio |")
    print("|---|---|---|---|")
    for label, qs in (("50,000 uniform", pool[:50_000].copy()), ("50,000 free", free[:50_000].copy())):
        out = np.empty(len(qs), dtype=np.bool_)
        paths = {"serial": lambda: kernels.valid_serial(qs, fast._unbounded, *arrays, out),
                 "alone": lambda: kernels.valid_parallel(qs, fast._unbounded, *arrays, out, 1)}
        times: dict[str, list[float]] = {name: [] for name in paths}
        for run in paths.values():
            run()
        for _ in range(repeats):
            for name, run in paths.items():
                t0 = time.perf_counter()
                run()
                times[name].append((time.perf_counter() - t0) / len(qs) * 1e9)
        ratio = statistics.median(times["alone"]) / statistics.median(times["serial"])
        print(f"| {label} | {_cell(times['serial'])} | {_cell(times['alone'])} | {ratio:.2f} |")


def _per_call(checker: CollisionChecker, free: np.ndarray, repeats: int) -> None:
    a, b = free[:300], free[300:600]
    print("\n| is_motion_valid, one motion per call | numba threads | states per motion | us per call | M states/s |")
    print("|---|---|---|---|---|")
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        scene.set_threads(threads)
        for scale in (1e-4, 0.05, 0.3, 1.0):
            ends = a + scale * (b - a)
            calls, rates = [], []
            checks = 0
            for _ in range(repeats):
                before = checker.checks
                t0 = time.perf_counter()
                for q0, q1 in zip(a, ends):
                    checker.is_motion_valid(q0, q1)
                seconds = time.perf_counter() - t0
                checks = checker.checks - before
                calls.append(seconds / len(a) * 1e6)
                rates.append(checks / seconds / 1e6)
            print(f"| scale {scale:g} of a free pair | {threads} | {checks / len(a):.0f} | {_cell(calls, 2)} | {_cell(rates, 2)} |")
        states = free[:2000]
        calls = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for q in states:
                checker.is_valid(q)
            calls.append((time.perf_counter() - t0) / len(states) * 1e6)
        print(f"| is_valid (one state per call) | {threads} | 1 | {_cell(calls, 2)} | |")


def _back_to_back(checker: CollisionChecker, pool: np.ndarray, repeats: int) -> None:
    rng = np.random.default_rng(1)
    batches = pool[rng.integers(len(pool), size=(40, 1024))]
    print("\n| 40 batches of 1,024 uniform states back to back | numba threads | M states/s |\n|---|---|---|")
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        scene.set_threads(threads)
        for batch in batches[:3]:
            checker.is_valid_batch(batch)
        rates = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for batch in batches:
                checker.is_valid_batch(batch)
            rates.append(batches.shape[0] * batches.shape[1] / (time.perf_counter() - t0) / 1e6)
        print(f"| is_valid_batch | {threads} | {_cell(rates, 2)} |")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", default="train/ws01.yaml", help="a shipped workspace (folder/name)")
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--calls-only", action="store_true",
                        help="only the per-call rows (public API only: also runs against an older checkout on PYTHONPATH)")
    args = parser.parse_args()
    workspace = load_workspace(str(resources.files("kgp") / "assets" / "workspaces" / args.workspace))
    checker = CollisionChecker(workspace)
    rng = np.random.default_rng(0)
    pool = checker.robot.sample(rng, 300_000)
    free = pool[checker.is_valid_batch(pool)]
    checker.is_motion_valid(free[0], free[1])  # load the kernels before timing
    print(f"workspace {workspace.name}; {os.cpu_count()} cores, numba {numba.__version__}, "
          f"load average {os.getloadavg()[0]:.1f}; median (min - max) of {args.repeats} interleaved runs\n")
    scene.set_threads(1)
    if not args.calls_only:
        _per_state(checker, pool, free, args.repeats)
    _per_call(checker, free, args.repeats)
    if not args.calls_only:
        _back_to_back(checker, pool, args.repeats)
    scene.set_threads(numba.config.NUMBA_NUM_THREADS)
    checker.close()
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
