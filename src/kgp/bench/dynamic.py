"""The dynamic benchmark (paper section V-B): executing plans among the worker's moving arm.

Every row runs the same seeded episodes (start, goal, start time in the
motion) through :func:`kgp.simulate.simulate`:

- ``kg-b``, ``kg-hybrid``: plan, then re-plan with that planner whenever a
  collision is coming;
- ``never-replan``: kg-b's first plan, followed blindly (the paper's
  baseline that "blindly pushes the human arm");
- ``rrtconnect-replan``: ``rrtconnect-simplify`` (RRTConnect, then OMPL's
  simplification) for the plan and every re-plan;
- ``rrtconnect-fast-replan`` (only when named): the same with
  ``rrtconnect-fast-simplify`` (:mod:`kgp.planner.rrtconnect`, kgp's shortcuts);
- ``kg-hybrid-fast`` (only when named): plan and re-plan with ``kg-hybrid-fast``
  (:mod:`kgp.planner.hybrid_fast`).

Episodes run one after another in this process, so re-planning latencies
are measured without other workers competing for the cores. Outputs:
``runs.csv`` (one row per row x episode), ``replans.csv`` (every planner
call during execution), ``summary.json`` and ``summary.md``; the summary is
computed from those two CSV files' records alone.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from kgp.bench.problems import ROADMAP_NODES
from kgp.bench.report import _markdown, _num, _stats, write_csv
from kgp.collision import CollisionChecker
from kgp.contract.ompl import seed_ompl
from kgp.errors import InputError
from kgp.files.atomic import atomic_write_text
from kgp.files.formats import DYNAMIC_REPLAN_COLUMNS, DYNAMIC_RUN_COLUMNS, DYNAMIC_SUMMARY_FORMAT
from kgp.human import HumanMotion
from kgp.planner.queries import random_query
from kgp.planner.registry import make_replanner
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.simulate.episode import EpisodeResult, SimulationConfig, simulate
from kgp.world.workspace import Workspace

#: The paper's simulated success rate of KG-Planner with re-planning (section V-B).
PAPER_DYNAMIC_SUCCESS = 0.794
_EPISODE_STREAM = 11


@dataclass(frozen=True)
class DynamicRow:
    """One benchmark row: a planner and whether it re-plans."""

    label: str
    planner: str
    replan: bool

    @property
    def needs_model(self) -> bool:
        from kgp.planner.registry import needs_model

        return needs_model(self.planner)


ROWS = {
    "kg-b": DynamicRow("kg-b", "kg-b", True),
    "kg-hybrid": DynamicRow("kg-hybrid", "kg-hybrid", True),
    "never-replan": DynamicRow("never-replan", "kg-b", False),
    "rrtconnect-replan": DynamicRow("rrtconnect-replan", "rrtconnect-simplify", True),
    "rrtconnect-fast-replan": DynamicRow("rrtconnect-fast-replan", "rrtconnect-fast-simplify", True),
    "kg-hybrid-fast": DynamicRow("kg-hybrid-fast", "kg-hybrid-fast", True),
}
#: The rows of a run that names none (rrtconnect-fast-replan and kg-hybrid-fast only when asked for).
DEFAULT_ROWS = ("kg-b", "kg-hybrid", "never-replan", "rrtconnect-replan")


def make_rows(labels: Iterable[str] | None = None) -> list[DynamicRow]:
    """The rows named ``labels`` (default: :data:`DEFAULT_ROWS`), in that order."""
    out = []
    for label in labels or DEFAULT_ROWS:
        if label not in ROWS:
            raise InputError(f"unknown dynamic benchmark row {label!r}; allowed: {', '.join(ROWS)}")
        out.append(ROWS[label])
    return out


@dataclass(frozen=True, eq=False)
class DynamicEpisode:
    """One episode: a query and when in the motion it starts.

    Attributes:
        index: position in the benchmark.
        start, goal: the query [rad] (6,), valid and reachable with the arm parked.
        t0: motion time [s] at which the episode starts; the arm does not touch ``start`` then.
        seed: seed of the planner calls.
    """

    index: int
    start: np.ndarray
    goal: np.ndarray
    t0: float
    seed: int


def make_episodes(checker: CollisionChecker, motion: HumanMotion, count: int, seed: int = 0,
                  horizon_s: float = 0.0) -> list[DynamicEpisode]:
    """``count`` seeded episodes: random non-trivial queries of the static scene (arm parked) and start times.

    Start times are uniform in the motion, ``horizon_s`` [s] (the episodes'
    time limit) before its end where it is that long, so that no episode
    runs into the still pose after the motion's end; one at which the arm
    touches the start configuration is drawn again.
    """
    if count < 1:
        raise InputError(f"--episodes must be >= 1, got {count}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, _EPISODE_STREAM]))
    static = checker.with_human(None)  # the queries are the static scene's
    roadmap = Roadmap(static, RoadmapConfig(nodes=ROADMAP_NODES, seed=int(rng.integers(2**31))))
    queries = [random_query(static, rng, roadmap=roadmap) for _ in range(count)]
    episodes = []
    for index, (start, goal) in enumerate(queries):
        for _ in range(1000):
            t0 = float(rng.uniform(motion.start, max(motion.start, motion.end - horizon_s)))
            if checker.with_human(motion.at(t0)).is_valid(start):
                break
        else:
            raise InputError(f"the arm touches episode {index}'s start configuration all through the motion")
        episodes.append(DynamicEpisode(index, start, goal, t0, int(rng.integers(2**31))))
    return episodes


def contact_classes(result: EpisodeResult) -> dict[str, int]:
    """Every contact tick of an episode, classified: the robot moved during that tick
    (``contacts_moving``: it touched the arm while moving) or stood still, holding, and the arm
    reached it (``contacts_holding``). The two add up to ``result.contacts``."""
    moving = int(np.count_nonzero(result.contact_ticks & result.moving))
    return {"contacts_moving": moving, "contacts_holding": result.contacts - moving}


def record(row: DynamicRow, workspace: str, episode: DynamicEpisode, result: EpisodeResult, wall_s: float,
           prediction: str = "known") -> dict[str, Any]:
    """The runs.csv record of one episode (``prediction``: what the robot knew of the arm)."""
    latencies = result.replan_latencies_s
    return {
        "planner": row.label, "base_planner": row.planner, "replan": row.replan, "workspace": workspace,
        "episode": episode.index, "t0_s": episode.t0, "success": result.success, "status": result.status,
        "time_to_goal_s": result.time_to_goal_s, "contacts": result.contacts, **contact_classes(result),
        "first_contact_s": result.first_contact_s,
        "replans": len(result.replans), "replans_solved": sum(r.success for r in result.replans),
        "initial_plan_s": result.initial_plan_s,
        "replan_latency_median_s": float(np.median(latencies)) if len(latencies) else math.nan,
        "replan_latency_max_s": float(latencies.max()) if len(latencies) else math.nan,
        "path_cost_m": result.path_cost_m, "joint_path_rad": result.joint_path_rad, "wall_s": wall_s,
        "reason": result.reason, "prediction": prediction, "min_separation_m": result.min_separation_m,
        "ways_out": len(result.retreats), "cornered": len(result.cornered),
    }


def run_dynamic(workspace: Workspace, motion: HumanMotion, episodes: list[DynamicEpisode], rows: list[DynamicRow],
                config: SimulationConfig, model=None, seed: int = 0,
                on_result: Callable[[dict[str, Any]], None] | None = None,
                backend: str = "fast", on_episode: Callable[[dict[str, Any], EpisodeResult], None] | None = None,
                ) -> tuple[list[dict], list[dict]]:
    """Run every row on every episode, sequentially, with the ``backend``; returns (run records, re-plan records).
    ``on_result`` gets each run record, ``on_episode`` the record and the episode's result."""
    if workspace.human is None:
        raise InputError(f"{workspace.name} has no human section; the dynamic benchmark needs the worker's arm")
    if any(r.needs_model for r in rows) and model is None:
        raise InputError("the neural rows need a model (--model)")
    runs, calls = [], []
    with CollisionChecker(workspace, backend=backend) as checking:
        for row in rows:
            planner = make_replanner(row.planner, model=model)
            row_config = replace(config, replan=row.replan)
            if episodes:
                _warm_up(checking, motion, episodes[0], planner, row_config, model)
            seed_ompl(seed)  # after the warm-up: each row's episodes see OMPL's generator from the seed
            for episode in episodes:
                began = time.perf_counter()
                result = simulate(checking, motion, episode.start, episode.goal, planner, row_config, t0=episode.t0,
                                  seed=episode.seed)
                runs.append(record(row, workspace.name, episode, result, time.perf_counter() - began, config.prediction))
                calls += [{"planner": row.label, "episode": episode.index, "time_s": r.time_s, "latency_s": r.latency_s,
                           "success": r.success, "scope": r.scope} for r in result.replans]
                if on_result is not None:
                    on_result(runs[-1])
                if on_episode is not None:
                    on_episode(runs[-1], result)
    return runs, calls


def _warm_up(checker: CollisionChecker, motion: HumanMotion, episode: DynamicEpisode, planner, config: SimulationConfig,
             model) -> None:
    """Every kernel a row's episodes call (the planner's, the checker's, the separation's) loaded before the first
    timed one: the first episode for 2 s of simulated time, its result dropped. Without it the first episodes
    pay numba's loading (seconds after an edit or a fresh install) inside their wall-clock budgets: their initial
    plans time out, their re-plans report it as latency."""
    from kgp.planner.warm import warm_up

    warm_up(checker, model)
    simulate(checker, motion, episode.start, episode.goal, planner, replace(config, episode_time_s=min(2.0, config.episode_time_s)),
             t0=episode.t0, seed=episode.seed)


# --- report -----------------------------------------------------------------------------------
def summarize(runs: list[dict[str, Any]], calls: list[dict[str, Any]], rows: Iterable[str]) -> dict[str, Any]:
    """Per-row statistics from the records of runs.csv and replans.csv."""
    planners = {}
    for label in rows:
        mine = [r for r in runs if r["planner"] == label]
        ok = [r for r in mine if r["success"]]
        latencies = [c["latency_s"] for c in calls if c["planner"] == label]
        separations = [float(r["min_separation_m"]) for r in mine if math.isfinite(float(r["min_separation_m"]))]
        planners[label] = {
            "episodes": len(mine),
            "successes": len(ok),
            "success_rate": len(ok) / len(mine) if mine else None,
            "collision_episodes": sum(r["contacts"] > 0 for r in mine),
            "collision_rate": sum(r["contacts"] > 0 for r in mine) / len(mine) if mine else None,
            "contact_ticks": _stats([float(r["contacts"]) for r in mine]),
            "contact_ticks_moving": sum(int(r["contacts_moving"]) for r in mine),
            "contact_ticks_holding": sum(int(r["contacts_holding"]) for r in mine),
            "replans_per_episode": _stats([float(r["replans"]) for r in mine]),
            "replan_latency_s": _stats(latencies),
            "replan_latency_max_s": max(latencies) if latencies else None,
            "initial_plan_s": _stats([r["initial_plan_s"] for r in mine if math.isfinite(r["initial_plan_s"])]),
            "path_cost_m": _stats([r["path_cost_m"] for r in ok]),
            "time_to_goal_s": _stats([r["time_to_goal_s"] for r in ok]),
            "min_separation_m": _stats(separations),
            "min_separation_least_m": min(separations) if separations else None,
            "held_contacts": [{"episode": r["episode"], "ticks": int(r["contacts_holding"]), "cornered": int(r["cornered"])}
                              for r in mine if int(r["contacts_holding"]) > 0],
            "statuses": {s: sum(r["status"] == s for r in mine) for s in sorted({r["status"] for r in mine})},
        }
    return {"format": DYNAMIC_SUMMARY_FORMAT, "episodes": len({r["episode"] for r in runs}),
            "prediction": runs[0]["prediction"] if runs else None,
            "paper_success_rate": PAPER_DYNAMIC_SUCCESS, "planners": planners}


TABLE_HEADER = ["Planner", "Success rate", "Collisions", "Contact ticks: moving / holding", "Re-plans / episode", "Re-plan latency median (ms)",
                "Re-plan latency p95 (ms)", "Path cost (m)", "Time to goal (s)", "Separation least / median (mm)", "Statuses"]


def table_rows(summary: dict[str, Any]) -> list[list[str]]:
    def ms(v) -> str:
        return "-" if v is None else f"{v * 1000:.1f}"

    out = []
    for label, s in summary["planners"].items():
        rate = "-" if s["success_rate"] is None else f"{s['success_rate'] * 100:.1f}% ({s['successes']}/{s['episodes']})"
        lat = s["replan_latency_s"]
        cost = s["path_cost_m"]
        out.append([label, rate, f"{s['collision_episodes']}/{s['episodes']}",
                    f"{s['contact_ticks_moving']} / {s['contact_ticks_holding']}", _num(s["replans_per_episode"]["mean"], 1),
                    ms(lat["median"]), ms(lat["p95"]),
                    "-" if cost["mean"] is None else f"{cost['mean']:.3f} ± {cost['std']:.3f}",
                    _num(s["time_to_goal_s"]["mean"], 2), _separation(s),
                    ", ".join(f"{k} {v}" for k, v in s["statuses"].items())])
    return out


def _separation(s: dict[str, Any]) -> str:
    """The least and the median over episodes of each episode's smallest robot-arm distance, in mm."""
    least, median = s.get("min_separation_least_m"), (s.get("min_separation_m") or {}).get("median")
    return "-" if least is None else f"{least * 1000:.0f} / {median * 1000:.0f}"


def _held(summary: dict[str, Any]) -> str:
    """The episodes with contacts while holding, per row, and how often no way out was clear in each."""
    lines = [f"- {label}: " + ", ".join(f"episode {h['episode']} ({h['ticks']} ticks; no way out clear "
                                        f"{h['cornered']} times)" for h in s["held_contacts"])
             for label, s in summary["planners"].items() if s.get("held_contacts")]
    return "Contacts while holding:\n\n" + ("\n".join(lines) if lines else "none")


def summary_markdown(summary: dict[str, Any], meta: dict[str, Any]) -> str:
    config = meta.get("config", {})
    return "\n\n".join([
        f"# Dynamic benchmark summary\n\n{summary['episodes']} episodes in {meta.get('workspace', '?')} with the motion "
        f"{meta.get('motion', '?')}; seed {meta.get('seed')}; control at {config.get('rate_hz')} Hz, "
        + (f"timed trajectories (UR5e limits x {config.get('velocity_scale')} / {config.get('acceleration_scale')}, "
           f"retreat {config.get('retreat_rad')} rad)" if config.get("timed") else f"joint speed <= {config.get('speed_rad_s')} rad/s")
        + f", look-ahead {config.get('lookahead_s')} s, episode time {config.get('episode_time_s', config.get('time_limit_s'))} s, "
        f"re-plan budget {config.get('replan_time_s')} s; prediction {config.get('prediction', 'known')}"
        + (f" (body {config.get('body_speed_m_s')} m/s, hand {config.get('hand_speed_m_s')} m/s, sensing noise "
           f"{config.get('sensing_noise_m')} m, latency {config.get('sensing_latency_s')} s)"
           if config.get("prediction") == "bounded" else "")
        + f"; {meta.get('wall_s', 0):.1f} s wall time, one process on {meta.get('cpus', '?')} CPU(s).",
        "Success: goal reached, no contact, within the time limit (paper, section V-B: "
        f"{PAPER_DYNAMIC_SUCCESS * 100:.1f}% for KG-Planner). Collisions: episodes with any contact. "
        "Contact ticks: every tick with a contact, the robot moving during it or standing still (holding, the arm reaching it). "
        "Latency: wall-clock of every re-plan call (planned ways out included). Path cost: flange path length of the "
        "executed motion, successful episodes. Separation: each episode's smallest distance robot-arm (timed, fast checker).",
        _markdown(TABLE_HEADER, table_rows(summary)),
        _held(summary),
    ]) + "\n"


def write_dynamic_report(out: Path, runs: list[dict], calls: list[dict], rows: list[str], meta: dict[str, Any]) -> dict[str, Any]:
    """Write runs.csv, replans.csv, summary.json and summary.md into ``out``; return the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "runs.csv", DYNAMIC_RUN_COLUMNS, runs)
    write_csv(out / "replans.csv", DYNAMIC_REPLAN_COLUMNS, calls)
    summary = summarize(runs, calls, rows)
    summary["run"] = meta
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    atomic_write_text(out / "summary.md", summary_markdown(summary, meta))
    return summary
