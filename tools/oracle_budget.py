"""RRT* budget vs a stored oracle dataset: re-plan its first problems at several budgets.

Run:  python tools/oracle_budget.py data/oracle-800.h5 [--per 4] [--budgets 0.2 0.3 1.0] [--seeds 2]
        [--checker fast|pybullet]

For the first ``--per`` problems of every workspace in the dataset, RRT* +
simplification (the oracle's planner) at each budget, ``--seeds`` OMPL seeds each;
prints solved runs, the mean and median flange cost over the dataset's stored cost
(where both solved) and the mean time per problem. Used for docs/oracle.md.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.oracle.dataset import read_dataset
from kgp.planning.ompl import plan_ompl, seed_ompl


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("data")
    parser.add_argument("--per", type=int, default=4)
    parser.add_argument("--budgets", type=float, nargs="+", default=[0.2, 0.3, 1.0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--checker", default="fast")
    args = parser.parse_args()
    data = read_dataset(args.data)
    stored, costs, times = [], [], []
    for name, workspace in data.workspaces.items():
        checker = CollisionChecker(workspace, backend=args.checker)
        for p in [p for p in range(len(data.start)) if str(data.workspace[p]) == name and data.index[p] < args.per]:
            row_costs, row_times = [], []
            for budget in args.budgets:
                for s in range(args.seeds):
                    seed_ompl(7919 * p + s)
                    t0 = time.perf_counter()
                    result = plan_ompl(checker, data.start[p], data.goal[p], "rrtstar", budget, simplify=True)
                    row_times.append(time.perf_counter() - t0)
                    row_costs.append(result.ee_path_length_m if result.success else np.nan)
            stored.append(float(data.cost_ee_m[p]) if data.status[p] == "solved" else np.nan)
            costs.append(row_costs)
            times.append(row_times)
        checker.close()
    stored_a, cost_a, time_a = np.array(stored), np.array(costs), np.array(times)
    print(f"{len(stored_a)} problems; stored paths solved {int(np.sum(~np.isnan(stored_a)))}")
    for k, budget in enumerate(args.budgets):
        c = cost_a[:, k * args.seeds:(k + 1) * args.seeds]
        t = time_a[:, k * args.seeds:(k + 1) * args.seeds]
        solved = ~np.isnan(c)
        both = solved & ~np.isnan(stored_a)[:, None]
        ratio = (c / stored_a[:, None])[both]
        print(f"budget {budget:g} s ({args.checker}): solved {solved.sum()}/{solved.size} runs, cost / stored mean "
              f"{ratio.mean():.3f} median {np.median(ratio):.3f} on {both.sum()} runs, time per problem {t.mean():.3f} s")
    return 0


if __name__ == "__main__":
    from kgp._quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
