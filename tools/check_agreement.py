"""Compare the fast and the pybullet collision backends; explain every configuration where they differ.

Run:  python tools/check_agreement.py [--n 100000] [--poses 20] [--seed 0] [--only shipped dynamic round cases]

Every shipped workspace (train, unseen) gets ``--n`` uniform configurations;
the dynamic cell (dynamic/ws01-worker.yaml) gets ``--n`` configurations
spread over ``--poses`` poses of the worker's arm from its motion CSV; the two
cells with cylinders and spheres (docs/results/round/*-round.yaml, written by
tools/round_obstacles.py) ``--n`` each; then the hand-built contact cases
(kgp.agreement.cases). ``--only`` runs some of these sets. Differences are classed as in
kgp.agreement (surface: within 0.1 mm of an exact surface;
rounding: pybullet's 1 mm collision margin; history: pybullet's answer
depended on the state checked before it; outside: anything else). The exit
status is 1 if any difference is ``outside``.
"""

from __future__ import annotations

import argparse
import time
from importlib import resources
from pathlib import Path

import numpy as np

from kgp.agreement import Agreement, compare
from kgp.agreement.cases import contact_cases
from kgp.collision import CollisionChecker
from kgp.human import read_motion_csv
from kgp.world.workspace import load_workspace

FOLDER = resources.files("kgp") / "assets" / "workspaces"
ROUND = Path(__file__).resolve().parents[1] / "docs" / "results" / "round"
SETS = ("shipped", "dynamic", "round", "cases")
CHUNK = 20_000


def _row(label: str, result: Agreement, seconds: float) -> str:
    return (f"| {label} | {result.configurations:,} | {result.fast_free:,} | {result.pybullet_free:,} | {result.surface} | "
            f"{result.rounding} | {result.history} | {result.outside} | {seconds:.1f} |")


def static(path, n: int, rng: np.random.Generator) -> Agreement:
    workspace = load_workspace(str(path))
    total = Agreement()
    with CollisionChecker(workspace) as fast, CollisionChecker(workspace, backend="pybullet") as bullet:
        for first in range(0, n, CHUNK):
            total.add(compare(fast, bullet, fast.robot.sample(rng, min(CHUNK, n - first))))
    return total


def dynamic(path, n: int, poses: int, rng: np.random.Generator) -> Agreement:
    workspace = load_workspace(str(path))
    motion = read_motion_csv(workspace.human.motion)
    total = Agreement()
    with CollisionChecker(workspace) as fast, CollisionChecker(workspace, backend="pybullet") as bullet:
        for t in np.linspace(motion.start, motion.end, poses):
            joints = motion.at(t)
            total.add(compare(fast.with_human(joints), bullet.with_human(joints), fast.robot.sample(rng, n // poses)))
    return total


def hand_built() -> tuple[Agreement, list[str]]:
    total, lines = Agreement(), []
    for case in contact_cases():
        with CollisionChecker(case.workspace) as fast, CollisionChecker(case.workspace, backend="pybullet") as bullet:
            result = compare(fast.with_human(case.human), bullet.with_human(case.human), case.q[None])
        total.add(result)
        kind = result.differences[0].kind if result.differences else "agree"
        lines.append(f"| {case.name} | {'free' if result.fast_free else 'collision'} | "
                     f"{'free' if result.pybullet_free else 'collision'} | {kind} |")
    return total, lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000, help="configurations per workspace")
    parser.add_argument("--poses", type=int, default=20, help="poses of the worker's arm in the dynamic cell")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", nargs="+", choices=SETS, default=list(SETS), help="the sets to compare")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    print("| workspace | configurations | fast free | pybullet free | surface | rounding | history | outside | s |")
    print("|---|---|---|---|---|---|---|---|---|")
    grand = Agreement()
    for split in ("train", "unseen") if "shipped" in args.only else ():
        for entry in sorted((e for e in (FOLDER / split).iterdir() if e.name.endswith(".yaml")), key=lambda e: e.name):
            began = time.perf_counter()
            result = static(entry, args.n, rng)
            grand.add(result)
            print(_row(f"{split}/{entry.name}", result, time.perf_counter() - began), flush=True)
    if "dynamic" in args.only:
        began = time.perf_counter()
        result = dynamic(FOLDER / "dynamic" / "ws01-worker.yaml", args.n, args.poses, rng)
        grand.add(result)
        print(_row(f"dynamic/ws01-worker.yaml ({args.poses} arm poses)", result, time.perf_counter() - began), flush=True)
    for entry in sorted(ROUND.glob("*-round.yaml")) if "round" in args.only else ():
        began = time.perf_counter()
        result = static(entry, args.n, rng)
        grand.add(result)
        print(_row(f"round/{entry.name}", result, time.perf_counter() - began), flush=True)
    lines: list[str] = []
    if "cases" in args.only:
        began = time.perf_counter()
        cases, lines = hand_built()
        grand.add(cases)
        print(_row("hand-built contact cases", cases, time.perf_counter() - began))
    print(_row("**all**", grand, 0.0))
    if lines:
        print("\n| hand-built case | fast | pybullet | class |\n|---|---|---|---|")
        print("\n".join(lines))
    worst = sorted(grand.differences, key=lambda d: -abs(d.exact))[:10]
    if worst:
        print("\nlargest |exact clearance| among the differences [mm]: "
              + ", ".join(f"{d.kind} {d.exact * 1000:+.3f} (pybullet's shapes {d.rounded * 1000:+.3f})" for d in worst))
    return 1 if grand.outside else 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
