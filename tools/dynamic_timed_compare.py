"""Timed execution before and after the braking rule, side by side on the same episodes.

    python tools/dynamic_timed_compare.py --episodes 50 --variants base,new,new20 --out bench/timed-compare
    python tools/dynamic_timed_compare.py --episodes 50 --variants base20,new20 --lookahead 1.0

The dynamic benchmark's episodes (``kgp bench --dynamic -w workspaces/dynamic/ws01-worker.yaml
--seed 0 --timed``), every row, run interleaved in one process, episode by episode, through:

- ``base``: the timed loop of commit 67859f6 (``kgp.simulate.timed`` before the braking rule,
  the ways out along each joint, the per-sample contact check and the timed rejoin walk),
  read from git and loaded beside today's;
- ``new``: today's ``kgp.simulate.timed``;
- ``noaway``: today's without the single-joint ways out (the way back only);
- a ``20`` suffix (``new20``, ``base20``): the same with a 20 ms re-plan budget instead of 40 ms.

Interleaving gives every loop the same machine load, so their latencies compare. One line per
row and loop; with ``--out``, the benchmark's outputs (runs.csv, replans.csv, summary.md,
summary.json) per loop in ``OUT/LOOP``.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from kgp.bench.dynamic import ROWS, make_episodes, make_rows, record, write_dynamic_report
from kgp.collision import CollisionChecker
from kgp.contract.ompl import seed_ompl
from kgp.human import load_scene_with_arm
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner
from kgp.simulate import SimulationConfig
from kgp.simulate.scene import ArmScene

BASE_COMMIT = "67859f6"
ROOT = Path(__file__).resolve().parent.parent


def load_base():
    """The timed loop as it was at :data:`BASE_COMMIT`, as a module of its own."""
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{BASE_COMMIT}:src/kgp/simulate/timed.py"],
                          check=True, capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp()) / "timed_base.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("timed_base", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def runner(variant: str, base, config: SimulationConfig):
    """(the loop's run_timed, its config) for a variant name."""
    import kgp.simulate.timed as new

    name, budget = (variant[:-2], 0.02) if variant.endswith("20") else (variant, config.replan_time_s)
    if name not in ("base", "new", "noaway"):
        raise SystemExit(f"unknown variant {variant!r}; allowed: base, new, noaway, each with a 20 suffix")
    chosen = dataclasses.replace(config, replan_time_s=budget)
    if name == "base":
        return base.run_timed, chosen

    def run(*args):
        away = new._TimedRun._away
        if name == "noaway":
            new._TimedRun._away = lambda self, stop: []
        try:
            return new.run_timed(*args)
        finally:
            new._TimedRun._away = away

    return run, chosen


def line(label: str, variant: str, runs: list[dict], latencies: list[float], ways_out: int) -> str:
    ok = [r for r in runs if r["success"]]
    lat = np.array(latencies) * 1e3
    collided = [r["episode"] for r in runs if r["contacts"] > 0]
    timing = f"{np.median(lat):.1f} / {np.percentile(lat, 95):.1f} ms" if len(lat) else "-"
    to_goal = f"{np.median([r['time_to_goal_s'] for r in ok]):.2f} s" if ok else "-"
    statuses = {s: sum(r["status"] == s for r in runs) for s in sorted({r["status"] for r in runs})}
    return (f"{label:18s} {variant:8s} success {len(ok)}/{len(runs)}, collision episodes {len(collided)} {collided}, "
            f"contact ticks moving / holding {sum(r['contacts_moving'] for r in runs)} / "
            f"{sum(r['contacts_holding'] for r in runs)}, ways out {ways_out}, re-plans {len(lat)}, latency median / p95 "
            f"{timing}, time to goal {to_goal}; {statuses}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", default="workspaces/dynamic/ws01-worker.yaml")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--rows", default=",".join(ROWS))
    parser.add_argument("--variants", default="base,new")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lookahead", type=float, default=0.5, help="lookahead_s [s]")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    workspace, motion, _ = load_scene_with_arm(args.workspace, None)
    config = SimulationConfig(timed=True, lookahead_s=args.lookahead)
    base, variants, rows = load_base(), args.variants.split(","), make_rows(args.rows.split(","))
    loops = {v: runner(v, base, config) for v in variants}
    model = resolve_model(None, workspace.robot)
    seed_ompl(args.seed)
    out: dict[tuple[str, str], dict] = {}
    began = time.perf_counter()
    with CollisionChecker(workspace) as checker:
        episodes = make_episodes(checker, motion, args.episodes, seed=args.seed, horizon_s=config.episode_time_s)
        scene = ArmScene(checker, motion)
        for row in rows:
            planner = make_planner(row.planner, model=model)
            for episode in episodes:
                for variant, (run, chosen) in loops.items():
                    start = time.perf_counter()
                    result = run(scene, episode.start, episode.goal, planner, dataclasses.replace(chosen, replan=row.replan),
                                 episode.t0, episode.seed)
                    kept = out.setdefault((row.label, variant), {"runs": [], "calls": [], "lat": [], "out": 0})
                    kept["runs"].append(record(row, workspace.name, episode, result, time.perf_counter() - start))
                    kept["lat"] += list(result.replan_latencies_s)
                    kept["out"] += len(result.retreats)
                    kept["calls"] += [{"planner": row.label, "episode": episode.index, "time_s": r.time_s,
                                       "latency_s": r.latency_s, "success": r.success, "scope": r.scope}
                                      for r in result.replans]
    for (label, variant), kept in out.items():
        print(line(label, variant, kept["runs"], kept["lat"], kept["out"]))
    print(f"{len(episodes)} episodes, {len(rows)} rows, {len(variants)} loops: {time.perf_counter() - began:.0f} s wall; "
          f"load average {os.getloadavg()[0]:.1f} at the end")
    if args.out is not None:
        for variant, (_, chosen) in loops.items():
            mine = [k for (label, v), k in out.items() if v == variant]
            meta = {"workspace": workspace.name, "motion": str(motion.source) if hasattr(motion, "source") else args.workspace,
                    "seed": args.seed, "config": chosen.to_dict(), "model": "kg-static", "loop": variant,
                    "wall_s": sum(r["wall_s"] for k in mine for r in k["runs"]), "cpus": os.cpu_count()}
            write_dynamic_report(args.out / variant, [r for k in mine for r in k["runs"]], [c for k in mine for c in k["calls"]],
                                 [r.label for r in rows], meta)
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    sys.stdout.flush()
    exit_quietly(main())
