"""The 15 shipped workspaces load, render and meet the difficulty figures.

The figures are those in docs/workspaces.md, recomputed with the same seed and
sample sizes (regenerate both with: python tools/make_workspaces.py).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from conftest import REPO, SHIPPED
from kgp.collision import CollisionChecker, workspace_stats
from kgp.pictures.render import SceneRenderer
from kgp.world.workspace import load_workspace

FILES = sorted(SHIPPED.glob("train/*.yaml")) + sorted(SHIPPED.glob("unseen/*.yaml"))


def documented() -> dict[str, tuple[float, float]]:
    text = (REPO / "docs" / "workspaces.md").read_text()
    rows = re.findall(r"^\| (train|unseen) \| (\w+) \| \d+ \| ([0-9.]+) \| ([0-9.]+) \|$", text, flags=re.M)
    return {name: (float(free), float(hard)) for _, name, free, hard in rows}


def test_there_are_twelve_training_and_three_unseen_workspaces():
    assert [f.stem for f in FILES] == [f"ws{i:02d}" for i in range(1, 13)] + ["a", "b", "c"]
    assert (REPO / "workspaces" / "train" / "ws01.yaml").exists()  # the repo-level view


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_shipped_workspace_meets_the_difficulty_figures(path):
    import sys

    sys.path.insert(0, str(REPO / "tools"))
    try:
        import make_workspaces as generator
    finally:
        sys.path.pop(0)
    workspace = load_workspace(path)
    assert workspace.name == path.stem
    assert [b.name for b in workspace.obstacles] == ["table", "desktop", "monitor", "screwdriver_box", "container"]
    # docs/workspaces.md's figures were measured with the pybullet checker, as the generator picks the layouts
    with CollisionChecker(workspace, backend="pybullet") as checker:
        stats = workspace_stats(checker, np.random.default_rng(generator.STATS_SEED), generator.CONFIGS, generator.PAIRS)
    assert stats.free_fraction >= 0.30 and stats.nontrivial_fraction >= 0.25
    free, hard = documented()[workspace.name]
    assert (round(stats.free_fraction, 3), round(stats.nontrivial_fraction, 3)) == (free, hard)


def test_shipped_workspace_renders():
    with SceneRenderer(load_workspace(FILES[0]), width=64, height=48) as renderer:
        image = renderer.frame(np.zeros(6))
    assert image.shape == (48, 64, 3) and image.std() > 5  # not a blank frame


def test_the_shipped_dynamic_cell_is_ws01_with_the_default_worker_and_its_seed_1_motion():
    """workspaces/dynamic/ws01-worker.yaml: ws01's boxes, the default worker, and the motion
    `kgp human new -w workspaces/train/ws01.yaml --seed 1 --duration 120` wrote (docs/workspaces.md)."""
    from kgp.human import default_arm, read_motion_csv, synthesize_motion

    cell = load_workspace(SHIPPED / "dynamic" / "ws01-worker.yaml")
    ws01 = load_workspace(SHIPPED / "train" / "ws01.yaml")
    assert cell.obstacles == ws01.obstacles and cell.base == ws01.base
    assert cell.human is not None and cell.human.motion is not None
    arm = default_arm(ws01)
    assert cell.human.shoulder == arm.shoulder and cell.human.radii == arm.radii and cell.human.side == arm.side
    np.testing.assert_array_equal(cell.human.lengths, arm.lengths)
    shipped = read_motion_csv(cell.human.motion)
    again = synthesize_motion(ws01, arm, seed=1, duration=120.0)
    np.testing.assert_allclose(shipped.times, again.times, atol=1e-12)
    np.testing.assert_allclose(shipped.joints, again.joints, atol=1e-12)
