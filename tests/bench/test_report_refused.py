"""Refused problems (an endpoint in collision under the run's checker) are counted apart, not as failures."""

from __future__ import annotations

import numpy as np

from kgp.bench.report import summarize, summary_markdown


def _record(planner: str, problem: int, status: str, rng: np.random.Generator) -> dict:
    solved = status == "solved"
    return {"planner": planner, "workspace": f"ws0{problem % 3}", "problem": problem, "status": status,
            "success": solved, "ee_path_length_m": float(rng.uniform(1, 3)) if solved else float("nan"),
            "joint_path_length_rad": float(rng.uniform(2, 5)) if solved else float("nan"),
            "planning_time_s": float(rng.uniform(0.001, 0.2)), "collision_checks": int(rng.integers(10, 1000)),
            "reference_source": ""}


def test_refused_runs_leave_the_success_rate_and_are_reported():
    rng = np.random.default_rng(3)
    statuses = rng.choice(["solved", "failed", "timeout", "refused"], size=60, p=[0.6, 0.2, 0.1, 0.1])
    records = [_record("kg-b", i, str(s), rng) for i, s in enumerate(statuses)]
    row = summarize(records, ["kg-b"])["planners"]["kg-b"]
    refused = int(np.sum(statuses == "refused"))
    solved = int(np.sum(statuses == "solved"))
    assert refused > 0
    assert row["refused"] == refused and row["runs"] == 60 - refused
    assert row["success_rate"] == solved / (60 - refused)
    assert sum(c["runs"] for c in row["per_workspace"].values()) == 60 - refused
    assert row["statuses"]["refused"] == refused
    text = summary_markdown(summarize(records, ["kg-b"]), {"source": "test"})
    assert f"{refused} problem(s) refused" in text


def test_without_refusals_nothing_changes():
    rng = np.random.default_rng(4)
    records = [_record("rrt", i, "solved" if i % 4 else "failed", rng) for i in range(20)]
    row = summarize(records, ["rrt"])["planners"]["rrt"]
    assert row["refused"] == 0 and row["runs"] == 20 and row["success_rate"] == 15 / 20
    assert "Refused" not in summary_markdown(summarize(records, ["rrt"]), {"source": "test"})
