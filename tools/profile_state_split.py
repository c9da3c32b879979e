"""What one state evaluation of rrtconnect-fast costs, piece by piece: kinematics, the exact check, a proof.

Run:  python tools/profile_state_split.py [--data data/oracle-800.h5] [--limit 240] [--reps 7]

States: on every problem of the selection (tools/eval_planners.py's), the first RRTConnect steps from each end
toward four seeded uniform samples (OMPL's range), covered as :func:`kgp.planner.rrtconnect_kernel.swept` covers
them (its loop, copied here to record); every state it evaluates is recorded with its motion's closing rates and
the steps its proof asks (none for a single state, which is checked exactly). Then, per workspace, tight numba loops over the recorded states
(one process, interleaved, medians of ``--reps`` repeats): the capsules' segments alone (forward kinematics,
:func:`kgp.geometry.kernels.capsule_segments`), with the exact check (:func:`~kgp.geometry.kernels.free_at`) and
with the proof (:func:`kgp.planner.rrtconnect_clearance.clear_steps`, the states that have one). Prints ns per
state [all states; the proof's row counts its time over all states] and the load average.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np
from numba import njit

from kgp.collision import CollisionChecker
from kgp.geometry.kernels import capsule_segments, free_at
from kgp.planner import rrtconnect as fast
from kgp.planner import rrtconnect_bounds as bounds
from kgp.planner import rrtconnect_kernel as kernel
from kgp.planner.rrtconnect_clearance import clear_steps
from kgp.planner.rrtconnect_rates import motion_rates

sys.path.insert(0, os.path.dirname(__file__))
from eval_planners import dataset_queries


@njit
def _record(a, b, resolution, q, work, fifo, scene, levers, grown, relative, spread, log, rates, needs, count) -> None:
    """:func:`kgp.planner.rrtconnect_kernel.swept` on ``a -> b``, each state it evaluates appended to ``log`` with its
    motion (``rates``: the step, ``a``, ``b``) and the steps its proof asks (-1: checked exactly) from ``count[0]``."""
    capsules = scene[3]
    dof = a.shape[0]
    largest = 0.0
    for j in range(dof):
        largest = max(largest, abs(b[j] - a[j]))
    n = max(1, math.ceil(largest / resolution - 1e-9))
    motion_rates(a, b, 1.0 / n, levers, relative, scene, grown, spread)
    lows, highs = fifo[1], fifo[2]
    lows[0], highs[0] = 1, n
    head, tail = 0, 1
    while head < tail and count[0] < log.shape[0]:
        lo, hi = lows[head], highs[head]
        head += 1
        mid = (lo + hi) // 2
        for j in range(dof):
            q[0, j] = b[j] if mid == n else a[j] + mid / n * (b[j] - a[j])
        k = count[0]
        log[k] = q[0]
        rates[k, 0] = 1.0 / n
        rates[k, 1:1 + dof] = a
        rates[k, 1 + dof:1 + 2 * dof] = b
        needs[k] = max(mid - lo, hi - mid) if hi > lo else -1
        count[0] = k + 1
        clear = 0
        if hi > lo:
            rotations, translations, ends = work
            capsule_segments(q, 0, scene[0], scene[1], scene[2], capsules, scene[4], rotations, translations, ends)
            clear = clear_steps(work, needs[k], scene, levers, relative, grown, spread)
            if clear < 0:
                if not free_at(ends, capsules, scene[5], scene[6], scene[7], scene[8], scene[9], scene[10], scene[11]):
                    return
                clear = 0
        elif not kernel.free(q, work, scene):
            return
        if lo < mid - clear:
            lows[tail], highs[tail] = lo, mid - clear - 1
            tail += 1
        if mid + clear < hi:
            lows[tail], highs[tail] = mid + clear + 1, hi
            tail += 1


@njit
def _loop(mode, log, rates, needs, scene, levers, relative, work, grown, spread, reps) -> int:
    """``reps`` passes over the recorded states: 0 the segments, 1 with the proof, 2 with the exact check (each state's
    motion's rates computed first, :func:`kgp.planner.rrtconnect_rates.motion_rates`, in every mode)."""
    rotations, translations, ends = work
    dof = log.shape[1]
    total = 0
    for _ in range(reps):
        for i in range(log.shape[0]):
            motion_rates(rates[i, 1:1 + dof], rates[i, 1 + dof:1 + 2 * dof], rates[i, 0], levers, relative, scene, grown,
                         spread)
            capsule_segments(log, i, scene[0], scene[1], scene[2], scene[3], scene[4], rotations, translations, ends)
            if mode == 1 and needs[i] >= 0:
                total += clear_steps(work, needs[i], scene, levers, relative, grown, spread)
            elif mode == 2:
                total += free_at(ends, scene[3], scene[5], scene[6], scene[7], scene[8], scene[9], scene[10], scene[11])
    return total


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/oracle-800.h5")
    parser.add_argument("--limit", type=int, default=240)
    parser.add_argument("--reps", type=int, default=7)
    args = parser.parse_args()
    workspaces, queries = dataset_queries(args.data, args.limit)
    rng = np.random.default_rng(0)
    times = {0: [], 1: [], 2: []}
    states = proofs = 0
    for name, workspace in workspaces.items():
        checker = CollisionChecker(workspace)
        scene = checker.kernel_scene()
        levers, relative = bounds.levers(checker, scene)
        lower, upper, extent = fast._limits(checker)
        q, work, fifo, grown, spread = kernel.scratch(lower, upper, checker.resolution, relative, scene)
        log, rates = np.empty((20000, len(lower))), np.empty((20000, 1 + 2 * len(lower)))
        needs, count = np.empty(20000, dtype=np.int64), np.zeros(1, dtype=np.int64)
        for _, a, b, _ in (q for q in queries if q[0] == name):
            for end in (a, b):
                for _ in range(4):
                    sample = lower + (upper - lower) * rng.random(6)
                    d = np.linalg.norm(sample - end)
                    target = sample if d <= 0.2 * extent else end + (sample - end) * 0.2 * extent / d
                    _record(np.ascontiguousarray(end, dtype=float), target, checker.resolution, q, work, fifo, scene,
                            levers, grown, relative, spread, log, rates, needs, count)
        n = int(count[0])
        log, rates, needs = log[:n], rates[:n], needs[:n]
        states, proofs = states + n, proofs + int(np.sum(needs >= 0))
        for mode in times:
            _loop(mode, log, rates, needs, scene, levers, relative, work, grown, spread, 1)
        split = {mode: [] for mode in times}
        for r in range(args.reps):
            for mode in ((0, 1, 2) if r % 2 == 0 else (2, 1, 0)):
                began = time.perf_counter()
                _loop(mode, log, rates, needs, scene, levers, relative, work, grown, spread, 3)
                split[mode].append((time.perf_counter() - began) / 3)
        for mode in times:
            times[mode].append(np.median(split[mode]))
        checker.close()
    print(f"{states} states recorded ({proofs} with a proof) on {len(workspaces)} workspaces; load average "
          f"{os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores)")
    fk, proof, exact = (1e9 * sum(times[m]) / states for m in (0, 1, 2))
    print(f"per state [ns]: segments (kinematics) {fk:.0f}; + exact check {exact - fk:.0f}; + proof {proof - fk:.0f} "
          f"(over all states; {1e9 * (sum(times[1]) - sum(times[0])) / max(proofs, 1):.0f} per proof)")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())
