"""The dynamic benchmark with one episode per seed: episode i drawn by ``kgp bench --dynamic --seed S+i
--episodes 1``, all run in one process and written as one report (runs.csv, replans.csv, summary.*).

    python tools/dynamic_seeds.py --seeds 100-149 --prediction bounded --rows kg-hybrid --out bench/bounded

Issue 26's runs ("50 episodes, seeds 100-149"): each seed's episode is the one ``kgp bench --dynamic``
draws first for that seed; timed execution at its defaults (look-ahead 1.0 s, re-plan budget 0.02 s).
Each episode's first contact while holding is classified (:func:`kgp.simulate.holds.classify_hold`: no way
out existed, or one did) into holds.json and the printed list.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

from kgp.bench.dynamic import make_episodes, make_rows, run_dynamic, summary_markdown, write_dynamic_report
from kgp.collision import CollisionChecker
from kgp.human import load_scene_with_arm
from kgp.planner.models import resolve_model
from kgp.simulate import SimulationConfig
from kgp.simulate.config import execution_defaults
from kgp.simulate.holds import classify_hold
from kgp.simulate.separation import Separation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-w", "--workspace", default="workspaces/dynamic/ws01-worker.yaml")
    parser.add_argument("--seeds", default="100-149", help="FIRST-LAST")
    parser.add_argument("--rows", default="kg-hybrid", help="comma-separated rows")
    parser.add_argument("--prediction", default="bounded")
    parser.add_argument("--sensing-noise", type=float, default=0.0)
    parser.add_argument("--sensing-latency", type=float, default=0.0)
    parser.add_argument("--replan-time", type=float, default=None, help="re-plan budget [s] (default: --timed's 0.02)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    first, last = (int(v) for v in args.seeds.split("-"))
    lookahead, budget = execution_defaults(True, None, args.replan_time)
    config = SimulationConfig(timed=True, lookahead_s=lookahead, replan_time_s=budget, prediction=args.prediction,
                              sensing_noise_m=args.sensing_noise, sensing_latency_s=args.sensing_latency)
    scene, motion, motion_path = load_scene_with_arm(args.workspace)
    with CollisionChecker(scene) as checker:
        episodes = [dataclasses.replace(make_episodes(checker, motion, 1, seed=seed, horizon_s=config.episode_time_s)[0],
                                        index=seed) for seed in range(first, last + 1)]
    rows = make_rows(args.rows.split(","))
    holds: list[dict] = []
    with CollisionChecker(scene) as checker:
        separation = Separation(checker)

    def classify(record: dict, result) -> None:
        kind = classify_hold(result, separation, motion, config)
        if kind is not None:
            holds.append({"row": record["planner"], "episode": record["episode"], "status": record["status"],
                          "contacts_holding": record["contacts_holding"], **kind})

    began = time.perf_counter()
    runs, calls = run_dynamic(scene, motion, episodes, rows, config, model=resolve_model(None, scene.robot), seed=first,
                              on_episode=classify)
    meta = {"workspace": scene.name, "motion": str(motion_path), "seed": args.seeds, "backend": "fast",
            "config": config.to_dict(), "model": "kg-general", "wall_s": time.perf_counter() - began,
            "cpus": os.cpu_count(), "workers": 1, "load_average": os.getloadavg(), "replan_time_s": budget}
    summary = write_dynamic_report(args.out, runs, calls, [r.label for r in rows], meta)
    (args.out / "holds.json").write_text(json.dumps(holds, indent=1) + "\n", encoding="utf-8")
    print(summary_markdown(summary, meta))
    for h in holds:  # the holding contacts, classified (kgp.simulate.holds)
        print(f"{h['row']} {h['episode']}: {h['class']} ({h['contacts_holding']} ticks; at rest from "
              f"{h['rested_s']:.2f} s, {1000 * h['gap_at_rest_m']:.0f} mm; {h['ticks_above_R']} ticks beyond R)")


if __name__ == "__main__":
    main()
