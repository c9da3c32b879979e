"""RRT* budget and convergence stop vs a stored oracle dataset: re-plan its first problems under several settings.

Run:  python tools/oracle_budget.py data/oracle-800.h5 [--per 4] [--seeds 2] [--jobs 2]
        [--budgets 1.0 0.2] [--converge 0.01:0.1 0.01:0.1@0.5] [--backend fast|pybullet] [--json out.json]
        [--reference earlier.json] [--from-json out.json]

For the first ``--per`` problems of every workspace in the dataset, RRT* +
simplification (the oracle's planner, :func:`kgp.contract.ompl.plan_ompl`) under
each setting, ``--seeds`` runs each: a fixed budget (``--budgets``, seconds), or a
convergence stop ``REL:WINDOW`` (:class:`kgp.contract.convergence.Convergence`) under
an upper bound ``@TIME`` (default 1 s, the oracle's ``--time``). Every problem runs
all settings one after the other in the same worker, so a setting's times see the
same machine load as the others'. ``--jobs`` worker processes plan problems side by
side (2: as the oracle on this 2-core machine).

Prints per setting: solved runs; flange cost over the dataset's stored cost, mean
and median (runs where both solved); cost over the first setting's on the same
problem (its mean over seeds; problems both solved), or over the first setting of an
earlier run's ``--json`` file (``--reference``), mean and median of the runs' ratios and
the ratio of the mean costs over the problems both solved (the mean of ratios is biased
upwards by the runs' own noise); time per problem [s] (the
whole plan_ompl call: solve, simplification, validation) mean, median and p95;
runs the convergence rule ended; and the full ``--workspaces 12 --per 800`` run's
estimate on 2 cores: 9,600 x mean time / 2 / 0.92 efficiency + 30 s of roadmaps.
Used for docs/oracle.md.

OMPL takes one seed per process (:func:`kgp.contract.ompl.seed_ompl`), so a worker is
seeded once (``--seed`` + worker number) and its runs are successive draws: the
problems are reproducible, the paths are not bit-for-bit (wall-clock budgets).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import time
from dataclasses import dataclass

import numpy as np

#: Full oracle run the estimate is for: problems, cores, parallel efficiency, roadmaps [s].
FULL_PROBLEMS, CORES, EFFICIENCY, ROADMAPS_S = 9600, 2, 0.92, 30.0


@dataclass(frozen=True)
class Setting:
    """One way to plan: ``time_s`` budget, optionally with a convergence stop ``converge`` (REL:WINDOW)."""

    time_s: float
    converge: str | None = None

    @property
    def label(self) -> str:
        return f"{self.time_s:g} s fixed" if self.converge is None else f"converge {self.converge} @ {self.time_s:g} s"


def parse_settings(budgets: list[float], converge: list[str]) -> list[Setting]:
    out = [Setting(float(b)) for b in budgets]
    for spec in converge:
        rule, _, limit = spec.partition("@")
        out.append(Setting(float(limit) if limit else 1.0, rule))
    return out


_worker: dict = {}


def _init(data_path: str, backend: str, seed: int, settings: list[Setting]) -> None:
    from kgp.contract.ompl import seed_ompl
    from kgp.oracle.dataset import read_dataset

    worker = multiprocessing.current_process()._identity
    seed_ompl(seed + (worker[0] if worker else 0))
    _worker.update(data=read_dataset(data_path), backend=backend, settings=settings, checkers={})


def _plan(task: tuple[int, int]) -> dict:
    """All settings x seeds on problem ``p`` (row of the dataset), in this worker."""
    from kgp.collision import CollisionChecker
    from kgp.contract.convergence import parse_convergence
    from kgp.contract.ompl import plan_ompl

    p, seeds = task
    data = _worker["data"]
    name = str(data.workspace[p])
    checkers = _worker["checkers"]
    if name not in checkers:
        for old in checkers.values():
            old.close()
        checkers.clear()
        checkers[name] = CollisionChecker(data.workspaces[name], backend=_worker["backend"])
        # untimed: the first checks of a process compile the fast checker's kernels (seconds), which a timed run
        # would spend out of its budget (the oracle's workers compile them while building the roadmap)
        plan_ompl(checkers[name], data.start[p], data.goal[p], "rrtstar", 0.05, simplify=True)
    checker = checkers[name]
    runs = []
    for setting in _worker["settings"]:
        for _ in range(seeds):
            rule = None if setting.converge is None else parse_convergence(setting.converge)
            watch = None if rule is None else rule.watch()
            t0 = time.perf_counter()
            result = plan_ompl(checker, data.start[p], data.goal[p], "rrtstar", setting.time_s, simplify=True, converge=watch)
            runs.append({
                "setting": setting.label,
                "time_s": time.perf_counter() - t0,
                "cost_ee_m": result.ee_path_length_m if result.success else None,
                "converged": bool(watch is not None and watch.converged),
                "first_solution_s": None if watch is None else watch.first_solution_s,
            })
    stored = float(data.cost_ee_m[p]) if data.status[p] == "solved" else None
    return {"row": int(p), "workspace": name, "index": int(data.index[p]), "stored_cost_ee_m": stored, "runs": runs}


def summarise(problems: list[dict], labels: list[str], reference: list[dict] | None = None) -> list[str]:
    """One line per setting (the module docstring says what); ``reference``: another run's problems whose first
    setting is the yardstick instead of this run's first."""
    stored = np.array([np.nan if q["stored_cost_ee_m"] is None else q["stored_cost_ee_m"] for q in problems])

    def table(label: str, key: str) -> np.ndarray:
        return np.array([[np.nan if r[key] is None else float(r[key]) for r in q["runs"] if r["setting"] == label]
                         for q in problems], dtype=float)

    yardstick = labels[0]
    if reference is not None:
        first = reference[0]["runs"][0]["setting"]
        by_key = {(q["workspace"], q["index"]): [r["cost_ee_m"] for r in q["runs"] if r["setting"] == first] for q in reference}
        costs = [by_key.get((q["workspace"], q["index"]), []) for q in problems]
        base = np.array([np.mean([c for c in row if c is not None]) if any(c is not None for c in row) else np.nan for row in costs])
        yardstick = f"{first} (--reference)"
    else:
        base = np.nanmean(table(yardstick, "cost_ee_m"), axis=1) if problems else np.zeros(0)
    lines = [f"{len(problems)} problems; stored paths solved {int(np.sum(~np.isnan(stored)))}"]
    for label in labels:
        cost, times = table(label, "cost_ee_m"), table(label, "time_s")
        converged = table(label, "converged")
        solved = ~np.isnan(cost)
        vs_stored = (cost / stored[:, None])[solved & ~np.isnan(stored)[:, None]]
        vs_first = (cost / base[:, None])[solved & ~np.isnan(base)[:, None]]
        # mean of ratios over single runs is biased upwards by their noise (1 s runs over the 1 s mean: 1.000, one
        # 1 s run over another: 1.057 in docs/oracle.md's run); the ratio of mean costs on common problems is not
        mean_cost = np.array([np.mean(row[np.isfinite(row)]) if np.isfinite(row).any() else np.nan for row in cost])
        common = np.isfinite(mean_cost) & np.isfinite(base)
        of_means = mean_cost[common].sum() / base[common].sum()
        full_min = (FULL_PROBLEMS * times.mean() / CORES / EFFICIENCY + ROADMAPS_S) / 60
        lines.append(
            f"{label}: solved {int(solved.sum())}/{solved.size} runs; cost / stored mean {vs_stored.mean():.3f} "
            f"median {np.median(vs_stored):.3f} ({vs_stored.size} runs); cost / {yardstick} mean {vs_first.mean():.3f} "
            f"median {np.median(vs_first):.3f}, ratio of mean costs {of_means:.3f} ({int(common.sum())} problems); time per problem mean {times.mean():.3f} median {np.median(times):.3f} "
            f"p95 {np.percentile(times, 95):.3f} s; converged {int(converged.sum())}; full run ~{full_min:.1f} min"
        )
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("data")
    parser.add_argument("--per", type=int, default=4, help="first problems of each workspace")
    parser.add_argument("--budgets", type=float, nargs="*", default=[1.0, 0.2], help="fixed budgets [s]")
    parser.add_argument("--converge", nargs="*", default=[], help="REL:WINDOW[@TIME] convergence stops")
    parser.add_argument("--seeds", type=int, default=2, help="runs per setting and problem")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backend", "--checker", default="fast")
    parser.add_argument("--json", help="write every run here")
    parser.add_argument("--reference", help="a --json file of an earlier run on the same problems: its first setting "
                        "is the yardstick of the cost column (e.g. the 1 s runs, without planning them again)")
    parser.add_argument("--from-json", help="summarise this --json file instead of planning")
    args = parser.parse_args()
    reference = None
    if args.reference:
        with open(args.reference) as handle:
            reference = json.load(handle)["problems"]
    if args.from_json:
        with open(args.from_json) as handle:
            saved = json.load(handle)
        for line in summarise(saved["problems"], saved["settings"], reference):
            print(line)
        return 0
    settings = parse_settings(args.budgets, args.converge)
    if not settings:
        parser.error("give at least one --budgets or --converge setting")
    from kgp.contract.convergence import parse_convergence
    from kgp.oracle.dataset import read_dataset

    for setting in settings:
        if setting.converge is not None:
            parse_convergence(setting.converge)  # a bad spec fails here, not in a worker
    data = read_dataset(args.data)
    rows = [p for p in range(len(data)) if data.index[p] < args.per]
    load_before = open("/proc/loadavg").read().split()[:3]
    t0 = time.perf_counter()
    init = (os.fspath(args.data), args.backend, args.seed, settings)
    if args.jobs > 1:
        with multiprocessing.get_context("fork").Pool(args.jobs, _init, init) as pool:
            problems = pool.map(_plan, [(p, args.seeds) for p in rows], chunksize=1)
    else:
        _init(*init)
        problems = [_plan((p, args.seeds)) for p in rows]
    print(f"{len(settings)} settings x {args.seeds} runs on {len(rows)} problems, {args.jobs} worker(s), "
          f"{args.backend} checker, {time.perf_counter() - t0:.0f} s, load average {' '.join(load_before)} before, "
          f"{' '.join(open('/proc/loadavg').read().split()[:3])} after")
    for line in summarise(problems, [s.label for s in settings], reference):
        print(line)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"settings": [s.label for s in settings], "problems": problems}, handle)
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
