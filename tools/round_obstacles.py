"""What the shipped network does with cylinders and spheres it never saw in training.

Run:  python tools/round_obstacles.py [--out docs/results/round] [--per 50] [--time 2.0] [--seed 0]
        [--planners kg-b kg-hybrid rrtconnect] [--write-only]

Writes, from the unseen workspaces a and b, a *round* variant (the container an upright
bin, the screwdriver box a lying cylinder, plus a post and a ball in the arm's way:
format kgp-workspace/3) and a *boxed* variant (every cylinder and sphere replaced by its
oriented bounding box, format /1) into ``--out``. Then draws ``--per`` fresh problems per
workspace on the boxed variant (``kgp.bench.problems.fresh_problems``: reachable,
non-trivial there; every one is valid in the round variant too, whose obstacles lie
inside the boxes) and plans each, in this process, with every planner in three settings:

- ``boxed``: the boxed variant (checker and network see boxes);
- ``round, bounding``: the round variant; the network sees each cylinder or sphere as
  the corners of its bounding box (``kgp.world.obstacles.ROUND_CORNERS = "bounding"``), the
  checker the exact shapes;
- ``round, inscribed``: the same, the network seeing 4 points on each rim of a cylinder
  (the corners of the box inscribed in it; a sphere's inscribed cube).

Prints per setting and planner: success (all problems, and on those no setting joins by a
valid straight motion), median / p95 planning time, mean flange path cost; then per planner
the paired counts (problems one setting solved and the other did not) and the mean cost on
the problems every setting of that planner solved. Every
solved path was re-validated end to end by the planner. Used for docs/results.md
("Cylinders and spheres").
"""

from __future__ import annotations

import argparse
import time
from importlib import resources
from pathlib import Path

import numpy as np

import kgp.world.obstacles
from kgp.bench.problems import fresh_problems
from kgp.collision import CollisionChecker
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner, needs_model
from kgp.scenes import rounded
from kgp.world.workspace import Box, Cylinder, Sphere, Workspace, load_workspace, save_workspace

UNSEEN = resources.files("kgp") / "assets" / "workspaces" / "unseen"
#: Objects added to each cell, by workspace: a post and a ball where the arm reaches.
ADDED = {
    "a": (Cylinder("post", (0.42, -0.02, 0.3), 0.05, 0.6), Sphere("ball", (-0.25, 0.3, 0.45), 0.1)),
    "b": (Cylinder("post", (0.4, 0.05, 0.3), 0.05, 0.6), Sphere("ball", (-0.25, -0.3, 0.45), 0.1)),
}


def round_variant(workspace: Workspace) -> Workspace:
    """The container as an upright bin, the screwdriver box as a cylinder lying along its long side
    (:func:`kgp.scenes.rounded`), plus :data:`ADDED`."""
    return Workspace(f"{workspace.name}-round", obstacles=rounded(workspace).obstacles + ADDED[workspace.name], base=workspace.base, robot=workspace.robot)


def boxed_variant(workspace: Workspace) -> Workspace:
    """Every cylinder and sphere replaced by its oriented bounding box."""
    boxes = tuple(o if o.shape == "box" else Box(o.name, o.center, tuple(2 * o.half_extents), o.rpy) for o in workspace.obstacles)
    return Workspace(workspace.name.replace("-round", "-boxed"), obstacles=boxes, base=workspace.base, robot=workspace.robot)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/results/round")
    parser.add_argument("--per", type=int, default=50)
    parser.add_argument("--time", type=float, default=2.0, help="time limit of every plan [s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--planners", nargs="+", default=["kg-b", "kg-hybrid", "rrtconnect"])
    parser.add_argument("--write-only", action="store_true", help="write the workspaces, plan nothing")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rounds, boxed = [], []
    for name in ("a", "b"):
        base = load_workspace(str(UNSEEN / f"{name}.yaml"))
        rounds.append(round_variant(base))
        boxed.append(boxed_variant(rounds[-1]))
        for workspace in (rounds[-1], boxed[-1]):
            save_workspace(workspace, out / f"{workspace.name}.yaml")
    print(f"wrote {', '.join(str(out / f'{w.name}.yaml') for w in rounds + boxed)}", flush=True)
    if args.write_only:
        return 0
    problems = fresh_problems(boxed, args.per, seed=args.seed).problems
    twin = {b.name: r for b, r in zip(boxed, rounds)}
    model = resolve_model(None, "ur5e")
    settings = {"boxed": (None, False), "round, bounding": ("bounding", True), "round, inscribed": ("inscribed", True)}
    results: dict[tuple[str, str], list] = {}
    trivial: dict[str, np.ndarray] = {}
    for label, (corners, round_) in settings.items():
        if corners is not None:
            kgp.world.obstacles.ROUND_CORNERS = corners  # read by Cylinder.corners / Sphere.corners at every call
        checkers = {p.workspace: CollisionChecker(twin[p.workspace] if round_ else next(b for b in boxed if b.name == p.workspace))
                    for p in problems}
        trivial[label] = np.array([checkers[p.workspace].is_motion_valid(p.start, p.goal) for p in problems])
        print(f"\n{label}: {len(problems)} problems ({trivial[label].sum()} trivial here), time limit {args.time} s", flush=True)
        for name in args.planners:
            planner = make_planner(name, model=model if needs_model(name) else None)
            first = problems[0]
            planner.plan(checkers[first.workspace], first.start, first.goal, time_limit=args.time)  # warm
            t0 = time.perf_counter()
            rows = [planner.plan(checkers[p.workspace], p.start, p.goal, time_limit=args.time, seed=i) for i, p in enumerate(problems)]
            wall = time.perf_counter() - t0
            results[(label, name)] = rows
            times = np.array([r.planning_time_s for r in rows]) * 1000
            ok = [r for r in rows if r.success]
            per = ", ".join(f"{w.split('-')[0]} {np.mean([r.success for r, p in zip(rows, problems) if p.workspace == w]):.0%}"
                            for w in dict.fromkeys(p.workspace for p in problems))
            print(f"  {name:11s} success {len(ok)}/{len(rows)} ({len(ok) / len(rows):.0%}; {per}) | time median "
                  f"{np.median(times):.0f} ms p95 {np.percentile(times, 95):.0f} ms | cost {np.mean([r.ee_path_length_m for r in ok]):.3f} m "
                  f"| calls {np.mean([r.network_calls for r in rows]):.1f} | wall {wall:.0f} s", flush=True)
        for checker in checkers.values():
            checker.close()
    kgp.world.obstacles.ROUND_CORNERS = "bounding"
    print()
    hard = ~np.any(np.stack(list(trivial.values())), axis=0)  # non-trivial in every setting
    labels = list(settings)
    for name in args.planners:
        solved = {label: np.array([r.success for r in results[(label, name)]]) for label in labels}
        cells = ", ".join(f"{label} {solved[label][hard].sum()}/{hard.sum()}" for label in labels)
        pairs = ", ".join(f"{a} not {b}: {(solved[a] & ~solved[b]).sum()}, {b} not {a}: {(solved[b] & ~solved[a]).sum()}"
                          for a, b in ((labels[1], labels[0]), (labels[2], labels[1])))
        print(f"{name}: solved on the {hard.sum()} problems non-trivial everywhere: {cells}; paired: {pairs}")
    for name in args.planners:
        common = [i for i in range(len(problems)) if all(results[(label, name)][i].success for label in settings)]
        cells = ", ".join(f"{label} {np.mean([results[(label, name)][i].ee_path_length_m for i in common]):.3f} m" for label in settings)
        print(f"{name}: mean cost on the {len(common)} problems every setting solved: {cells}")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
