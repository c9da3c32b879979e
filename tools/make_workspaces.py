"""Write the shipped workspaces and docs/workspaces.md.

Regenerate with:  python tools/make_workspaces.py

The training workspaces ws01..ws12 are the disassembly template at the first
seeds >= 1 whose measured difficulty clears the shipping thresholds with a
margin; the unseen a, b, c are the same at the first such seeds >= 1001.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from kgp.collision import CollisionChecker, workspace_stats
from kgp.scenes import disassembly
from kgp.world.workspace import save_workspace

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "src" / "kgp" / "assets" / "workspaces"
# Shipping thresholds are 0.30 and 0.25; the margins cover sampling noise
# (about 0.01 and 0.025 standard error at 3000 configurations / 300 pairs).
MIN_FREE, MIN_NONTRIVIAL = 0.32, 0.28
CONFIGS, PAIRS, STATS_SEED = 3000, 300, 20261212


def pick(first_seed: int, names: list[str], folder: str) -> list[tuple[str, int, object]]:
    chosen = []
    seed = first_seed
    while len(chosen) < len(names):
        workspace = disassembly(seed, name=names[len(chosen)])
        # the shipped layouts were chosen with the pybullet checker: keep it, so a rerun picks the same seeds
        with CollisionChecker(workspace, backend="pybullet") as checker:
            stats = workspace_stats(checker, np.random.default_rng(STATS_SEED), CONFIGS, PAIRS)
        verdict = stats.free_fraction >= MIN_FREE and stats.nontrivial_fraction >= MIN_NONTRIVIAL
        print(f"seed {seed}: free {stats.free_fraction:.3f} non-trivial {stats.nontrivial_fraction:.3f} {'keep' if verdict else 'skip'}", file=sys.stderr)
        if verdict:
            save_workspace(workspace, OUT / folder / f"{workspace.name}.yaml")
            chosen.append((workspace.name, seed, stats))
        seed += 1
    return chosen


def main() -> int:
    train = pick(1, [f"ws{i:02d}" for i in range(1, 13)], "train")
    unseen = pick(1001, ["a", "b", "c"], "unseen")
    lines = [
        "# Shipped workspaces",
        "",
        "All are the `disassembly` template (`kgp workspace new --template disassembly --seed N`):",
        "the table the UR5e is bolted to (0.15 m from its back edge), a desktop computer, a monitor,",
        "a screwdriver box and a disassembly container, placed from the seed.",
        "",
        f"Figures: {CONFIGS} uniform configurations within the joint limits and {PAIRS} random",
        f"collision-free start/goal pairs per workspace, sampled with seed {STATS_SEED}, checked",
        "with kgp's pybullet checker at 0.01 rad. *Free* is the share of valid configurations,",
        "*non-trivial* the share of valid pairs whose straight joint-space motion collides.",
        "Shipping requires free >= 0.30 and non-trivial >= 0.25; the generator keeps the first",
        f"seeds measuring >= {MIN_FREE} and >= {MIN_NONTRIVIAL} to leave room for sampling noise.",
        "",
        "Regenerate: `python tools/make_workspaces.py`.",
        "",
        "| set | workspace | seed | free | non-trivial |",
        "|---|---|---|---|---|",
    ]
    for label, rows in (("train", train), ("unseen", unseen)):
        for name, seed, stats in rows:
            lines.append(f"| {label} | {name} | {seed} | {stats.free_fraction:.3f} | {stats.nontrivial_fraction:.3f} |")
    (ROOT / "docs" / "workspaces.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
