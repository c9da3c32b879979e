"""Factory of small real oracle datasets for the learning tests (graph, model, train).

The files are written with the oracle stage's own writer, so they carry the
``kgp-oracle/1`` layout; paths are start -> bent midpoint -> goal, each segment
accepted by the collision checker.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kgp.collision import CollisionChecker
from kgp.oracle.dataset import OracleRecord, OracleSettings, build_dataset, write_dataset
from kgp.robot.metrics import ee_path_length, joint_path_length
from kgp.scenes import TABLE
from kgp.world.workspace import Box, Workspace, load_workspace

REPO = Path(__file__).resolve().parents[1]


def small_workspace() -> Workspace:
    """Two boxes (the table and one pillar): fewer than the shipped five, to exercise padding."""
    pillar = Box("pillar", center=(0.5, 0.35, 0.3), size=(0.1, 0.1, 0.6))
    return Workspace(name="small", obstacles=(TABLE, pillar), robot="ur5e")


def make_dataset(tmp_path: Path, per: int = 6, seed: int = 0, names=("ws01", "small"), robot: str = "ur5e", test_every: int = 5) -> Path:
    """Write ``per`` problems for each workspace in ``names`` to ``tmp_path/oracle.h5``.

    Every ``test_every``-th problem is in the test split.
    """
    rng = np.random.default_rng(seed)
    workspaces = {}
    for name in names:
        workspaces[name] = small_workspace() if name == "small" else load_workspace(REPO / "workspaces" / "train" / f"{name}.yaml")
    records = []
    for name, workspace in workspaces.items():
        with CollisionChecker(workspace, resolution=0.05) as checker:
            index = 0
            while index < per:
                start = rng.uniform(-1.5, 1.5, 6)
                goal = np.clip(start + rng.uniform(-1.0, 1.0, 6), -np.pi, np.pi)
                mid = (start + goal) / 2 + rng.uniform(-0.2, 0.2, 6)
                path = np.stack([start, mid, goal])
                if not checker.is_path_valid(path):
                    continue
                records.append(
                    OracleRecord(
                        workspace=name, index=index, seed=int(rng.integers(1 << 62)), start=start, goal=goal,
                        split="test" if index % test_every == test_every - 1 else "train", status="solved",
                        planning_time_s=0.01, cost_ee_m=ee_path_length(path, workspace.base, robot=checker.robot),
                        cost_joint_rad=joint_path_length(path), waypoints=path,
                    )
                )
                index += 1
    out = Path(tmp_path) / "oracle.h5"
    write_dataset(out, build_dataset(OracleSettings(robot=robot, seed=seed), workspaces, records))
    return out
