"""Episode files (``kgp-episode/1``, JSON): one simulated execution (see docs/formats.md)."""

from __future__ import annotations

import json
import os

import numpy as np

from kgp.files.atomic import atomic_write_text
from kgp.files.formats import EPISODE_FORMAT
from kgp.files.json_values import json_number
from kgp.simulate.episode import EpisodeResult, SimulationConfig


def episode_document(result: EpisodeResult, workspace: str, start, goal, config: SimulationConfig,
                     motion: str = "", seed: int = 0) -> dict:
    """The JSON document of ``result``."""
    return {
        "format": EPISODE_FORMAT,
        "workspace": workspace,
        "motion": motion,
        "planner": result.planner,
        "replan": result.replan,
        "config": config.to_dict(),
        "seed": int(seed),
        "start": [float(v) for v in start],
        "goal": [float(v) for v in goal],
        "t0_s": float(result.t0),
        "success": result.success,
        "status": result.status,
        "reason": result.reason,
        "time_to_goal_s": json_number(result.time_to_goal_s),
        "contacts": result.contacts,
        "first_contact_s": json_number(result.first_contact_s),
        "path_cost_m": json_number(result.path_cost_m),
        "joint_path_rad": json_number(result.joint_path_rad),
        "initial_plan_s": json_number(result.initial_plan_s),
        "replans": [{"time_s": r.time_s, "latency_s": r.latency_s, "success": r.success, "scope": r.scope}
                    for r in result.replans],
        "retreats": [float(t) for t in result.retreats],
        "min_separation_m": json_number(result.min_separation_m),
        "cornered": [float(t) for t in result.cornered],
        "trajectory": {
            "times": np.asarray(result.times, dtype=float).tolist(),
            "configurations": np.asarray(result.configurations, dtype=float).tolist(),
            "plan": np.asarray(result.plan_ids, dtype=int).tolist(),
            "moving": np.asarray(result.moving, dtype=bool).tolist(),
            "contact": np.asarray(result.contact_ticks, dtype=bool).tolist(),
        },
    }


def write_episode(path: str | os.PathLike, result: EpisodeResult, workspace: str, start, goal,
                  config: SimulationConfig, motion: str = "", seed: int = 0) -> None:
    """Write ``result`` as a ``kgp-episode/1`` JSON file, atomically."""
    document = episode_document(result, workspace, start, goal, config, motion, seed)
    atomic_write_text(path, json.dumps(document, allow_nan=False) + "\n")
