"""Run the dynamic benchmark's episodes for one row and classify every contact.

    python tools/dynamic_contacts.py --episodes 50 --row kg-hybrid --timed --retreat 0.5
    python tools/dynamic_contacts.py --episodes 50 --row kg-hybrid            # constant speed

Same episodes as ``kgp bench --dynamic -w workspaces/dynamic/ws01-worker.yaml --seed 0``.
For each contact tick it says whether the robot moved during that tick or stood still
(holding, hit by the arm), and for the moving ones whether the robot's own motion went
*toward* the arm: with the arm held where it is at the tick's end, the robot penetrates
it deeper at its new configuration than at its previous one (or touched it only at the
new one). It also counts the retreats (timed execution only).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from kgp.bench.dynamic import make_episodes, make_rows
from kgp.collision import CollisionChecker
from kgp.human import load_scene_with_arm
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner
from kgp.simulate import SimulationConfig, simulate


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", default="workspaces/dynamic/ws01-worker.yaml")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--row", default="kg-hybrid")
    parser.add_argument("--timed", action="store_true")
    parser.add_argument("--retreat", type=float, default=0.5, help="retreat_rad (timed only; 0: off)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lookahead", type=float, default=0.5, help="lookahead_s")
    parser.add_argument("--velocity-scale", type=float, default=1.0, help="timed only")
    args = parser.parse_args()
    scene, motion, _ = load_scene_with_arm(args.workspace, None)
    config = SimulationConfig(timed=args.timed, retreat_rad=args.retreat, lookahead_s=args.lookahead,
                              velocity_scale=args.velocity_scale)
    row = make_rows([args.row])[0]
    planner = make_planner(row.planner, model=resolve_model(None, scene.robot) if row.needs_model else None)
    statuses: dict[str, int] = {}
    ticks = {"moving": 0, "moving toward the arm": 0, "holding": 0}
    episodes_with = {"a contact while moving": 0, "contacts only while holding": 0}
    latencies, to_goal, retreats = [], [], 0
    began = time.perf_counter()
    with CollisionChecker(scene) as checker:
        episodes = make_episodes(checker, motion, args.episodes, seed=args.seed, horizon_s=config.episode_time_s)
        for episode in episodes:
            result = simulate(checker, motion, episode.start, episode.goal, planner,
                              dataclasses.replace(config, replan=row.replan), t0=episode.t0, seed=episode.seed)
            statuses[result.status] = statuses.get(result.status, 0) + 1
            hits = np.flatnonzero(result.contact_ticks)
            for i in hits:
                ticks["moving" if result.moving[i] else "holding"] += 1
                if result.moving[i]:
                    at_tick = checker.with_human(motion.at(result.times[i]))
                    depth = [min([d for _, other, d in at_tick.contacts(q) if other.startswith("human")], default=0.0)
                             for q in (result.configurations[i - 1], result.configurations[i])]
                    ticks["moving toward the arm"] += depth[1] < depth[0]
            if len(hits):
                episodes_with["a contact while moving" if result.moving[hits].any() else "contacts only while holding"] += 1
                print(f"episode {episode.index}: {result.status}, {len(hits)} contact ticks "
                      f"({int(result.moving[hits].sum())} moving), {len(result.replans)} re-plans, {len(result.retreats)} retreats")
            latencies += list(result.replan_latencies_s)
            retreats += len(result.retreats)
            if result.success:
                to_goal.append(result.time_to_goal_s)
    lat = np.array(latencies) * 1e3
    mode = (f"timed, retreat {args.retreat} rad, velocity x {args.velocity_scale}" if args.timed else "constant speed 1 rad/s") \
        + f", look-ahead {args.lookahead} s"
    print(f"{args.row}, {mode}, {args.episodes} episodes: {statuses}")
    print(f"contact ticks {ticks}; episodes with {episodes_with}; retreats {retreats}")
    if len(lat):
        print(f"re-plan latency median {np.median(lat):.1f} ms, p95 {np.percentile(lat, 95):.1f} ms ({len(lat)} calls)")
    print(f"time to goal median {np.median(to_goal):.2f} s; wall {time.perf_counter() - began:.0f} s")
    return 0


if __name__ == "__main__":
    import os
    import sys

    code = main()
    sys.stdout.flush()
    os._exit(code)  # skip OMPL's nanobind "leaked ..." lines at interpreter exit
