"""rrtconnect-simplify: MoveIt's default pipeline (OMPL RRTConnect, then OMPL's path simplification in the time
the solve left), a planner of its own beside the raw rrtconnect, in kgp plan and in the benchmark's rows."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kgp.bench.protocol import Row, make_rows, run_row
from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner, planner_names
from kgp.world.workspace import save_workspace
from test_problem import cell


@pytest.fixture(scope="module")
def checker():
    with CollisionChecker(cell()) as checking:
        yield checking


@pytest.fixture(scope="module")
def around(checker):
    """A seeded query in :func:`cell` whose straight motion collides (round the pillar): RRTConnect's path has corners."""
    start, goal = random_query(checker, np.random.default_rng(5))
    assert not checker.is_motion_valid(start, goal)
    return start, goal


def test_it_is_registered_as_an_ompl_planner_that_always_simplifies():
    assert "rrtconnect-simplify" in planner_names(needs_model=False)
    planner = make_planner("rrtconnect-simplify")
    assert planner.name == "rrtconnect-simplify" and planner.ompl_name == "rrtconnect" and planner.simplify
    assert make_planner("rrtconnect-simplify", simplify=True).simplify
    with pytest.raises(InputError, match="'rrtconnect-simplify' always simplifies its path; plan with 'rrtconnect' for the raw path"):
        make_planner("rrtconnect-simplify", simplify=False)
    with pytest.raises(InputError, match="'rrtconnect-simplify' does not take simplfy"):
        make_planner("rrtconnect-simplify", simplfy=True)
    assert [r.label for r in make_rows([], ["rrtconnect", "rrtconnect-simplify"], [])] == ["rrtconnect", "rrtconnect-simplify"]


def test_its_time_includes_the_simplification_and_its_path_is_settled_under_its_name(checker, around):
    for seed in range(3):
        result = make_planner("rrtconnect-simplify").plan(checker, *around, time_limit=5.0, seed=seed)
        assert result.success and result.planner == "rrtconnect-simplify"
        assert 0.0 < result.simplification_time_s <= result.planning_time_s
        assert checker.is_path_valid(result.waypoints)
        assert np.array_equal(result.waypoints[0], around[0]) and np.array_equal(result.waypoints[-1], around[1])


def test_the_benchmark_row_keeps_its_simplification_and_the_raw_row_has_none(checker, around):
    raw = run_row(Row("rrtconnect"), checker, *around, max_time=5.0)
    pipeline = run_row(Row("rrtconnect-simplify"), checker, *around, max_time=5.0)
    assert raw.success and pipeline.success
    assert raw.result.simplification_time_s == 0.0 and pipeline.result.simplification_time_s > 0.0
    assert pipeline.result.planning_time_s >= pipeline.result.simplification_time_s


def test_kgp_plan_takes_it(around, tmp_path, capsys):
    from kgp.cli import _run

    workspace = tmp_path / "pcell.yaml"
    save_workspace(cell(), workspace)
    out = tmp_path / "path.json"
    argv = ["plan", "-w", str(workspace), "--planner", "rrtconnect-simplify", "--start", ",".join(map(str, around[0])),
            "--goal", ",".join(map(str, around[1])), "--time", "5", "--out", str(out)]
    assert _run(argv) == 0, capsys.readouterr().err
    document = json.loads(out.read_text())
    assert document["planner"] == "rrtconnect-simplify" and document["success"]
