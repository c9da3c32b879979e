"""Every table kgp prints fits the terminal with its cells whole (issue 24): at COLUMNS=80 and 200 no line is
wider, no cell is cut ("…"), and each planner name and success figure stands whole on a line.

The commands run in this process (``kgp.cli._run``) with the console kgp builds at start-up under that
``COLUMNS``; one runs as ``python -m kgp`` in a real environment.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from rich.console import Console

from conftest import SHIPPED
from kgp.cli._tables import key_values, print_rows, print_table
from learning_data import make_dataset

WS02 = str(SHIPPED / "train" / "ws02.yaml")
WORKER = str(SHIPPED / "dynamic" / "ws01-worker.yaml")  # a scene with the worker's arm and its motion
#: The longest names a table holds today.
LONG = ["rrtconnect-fast-simplify", "rrtconnect-simplify", "kg-hybrid"]


def fits(text: str, width: int, whole=()) -> None:
    lines = text.splitlines()
    assert lines, "nothing printed"
    assert max(len(line) for line in lines) <= width, "\n" + "\n".join(line for line in lines if len(line) > width)
    assert "…" not in text
    for cell in whole:
        assert any(cell in line for line in lines), f"{cell!r} is not whole on any line:\n{text}"


def rows_and_figures(out, runs: str) -> list[str]:
    """Each row's label and its success figure as the table writes it ("97.5% (117/120)"), from summary.json."""
    planners = json.loads((out / "summary.json").read_text())["planners"]
    return [*planners, *(f"{s['success_rate'] * 100:.1f}% ({s['successes']}/{s[runs]})" for s in planners.values())]


@pytest.fixture(params=[80, 200])
def columns(request, monkeypatch):
    """COLUMNS=width, and the console kgp's start-up builds under it, in every loaded command module."""
    monkeypatch.setenv("COLUMNS", str(request.param))
    fresh = Console()
    for name, module in list(sys.modules.items()):
        if name.startswith("kgp.cli") and hasattr(module, "console"):
            monkeypatch.setattr(module, "console", fresh)
    return request.param


@pytest.fixture
def kgp(capsys):
    from kgp.cli import _run

    def run(*args) -> str:
        capsys.readouterr()
        code = _run([str(a) for a in args])
        out, err = capsys.readouterr()
        assert code == 0, err
        return out

    return run


def _cells(rng: np.random.Generator) -> str:
    kind = rng.integers(4)
    if kind == 0:
        return str(rng.choice(LONG))
    if kind == 1:
        runs = int(rng.integers(1, 1000))
        done = int(rng.integers(0, runs + 1))
        return f"{done / runs * 100:.1f}% ({done}/{runs})"
    if kind == 2:
        return f"{rng.uniform(0, 10):.3f} ± {rng.uniform(0, 1):.3f}"
    return str(int(rng.integers(0, 10**6)))


@pytest.mark.parametrize("width", [200, 80, 60, 40])
def test_any_table_fits_with_its_cells_whole(width):
    """Seeded random tables of long names and figures: the right layout for each width, never a cut cell."""
    rng = np.random.default_rng(width)
    words = ["Planner", "Path", "cost", "(m)", "Success", "rate", "Re-plan", "latency", "p95", "(ms)", "Checks"]
    for _ in range(40):
        n = int(rng.integers(1, 11))
        header = [" ".join(rng.choice(words, size=rng.integers(1, 4))) for _ in range(n)]
        rows = [[_cells(rng) for _ in range(n)] for _ in range(int(rng.integers(1, 5)))]
        out = Console(file=io.StringIO(), width=width)
        print_table("a title that is long enough to wrap in a narrow terminal", header, rows, console=out)
        fits(out.file.getvalue(), width, {cell for row in rows for cell in row})


def test_the_benchs_wide_row_keeps_its_figures_at_80():
    """The issue's case: "97.5% (117/12…", "kg-hybr…", "rrtconn…"."""
    from kgp.bench.report import TABLE_HEADER

    figures = ["0.912 ± 0.310", "0.0123 ± 0.0101", "0.0100", "0.0300", "97.5% (117/120)", "12345"]
    rows = [[name, *figures] for name in LONG]
    out = Console(file=io.StringIO(), width=80)
    print_table("kgp bench: 120 problems, 360 run now in 12.3 s on 2 worker(s)", TABLE_HEADER, rows, console=out)
    fits(out.file.getvalue(), 80, [*LONG, *figures])


def test_name_value_tables_wrap_prose_only():
    table = key_values("plan")
    table.add_row("status", "[green]solved")
    table.add_row("ik", "pair 1 of 4 valid start/goal solution pairs, nearest first (--ik nearest) " * 2)
    table.add_row("collision checks", "123456")
    out = Console(file=io.StringIO(), width=80)
    print_rows(table, console=out)
    fits(out.file.getvalue(), 80, ["solved", "collision checks", "123456"])


def test_bench_tables(columns, kgp, tmp_path):
    out = kgp("bench", "-w", WS02, "--per", "2", "--planners", "kg-hybrid", "--against", "rrtconnect-fast-simplify",
              "rrtconnect-simplify", "--margins", "0.1", "--max-time", "0.3", "--model", "kg-static", "--jobs", "1",
              "--out", tmp_path / "bench")
    fits(out, columns, rows_and_figures(tmp_path / "bench", "runs"))


def test_bench_dynamic_table(columns, kgp, tmp_path):
    out = kgp("bench", "--dynamic", "-w", WORKER, "--episodes", "1", "--planners", "kg-hybrid",
              "rrtconnect-fast-replan", "--time-limit", "4", "--out", tmp_path / "dyn")
    fits(out, columns, rows_and_figures(tmp_path / "dyn", "episodes"))


def test_plan_and_trajectory_tables(columns, kgp, tmp_path):
    out = kgp("plan", "-w", WS02, "--planner", "rrtconnect-fast-simplify", "--out", tmp_path / "path.json",
              "--trajectory", tmp_path / "trajectory.csv")
    fits(out, columns, ["rrtconnect-fast-simplify on ws02", "solved", "collision checks"])
    out = kgp("trajectory", tmp_path / "path.json", "--out", tmp_path / "again.csv")
    fits(out, columns, ["time-optimal (stop at waypoints)"])


def test_simulate_table(columns, kgp):
    # the simplified pipeline: a raw RRTConnect path is too long to follow within the 8 s (one simplify default)
    out = kgp("simulate", "-w", WORKER, "--planner", "rrtconnect-fast-simplify", "--time-limit", "8", "--replan-time", "0.5")
    fits(out, columns, ["rrtconnect-fast-simplify on", "contact ticks", "executed flange path"])


def test_workspace_check_and_oracle_info_tables(columns, kgp, tmp_path):
    out = kgp("workspace", "check", WS02, "--samples", "20", "--pairs", "0")
    fits(out, columns, ["ws02"])
    out = kgp("oracle", "info", make_dataset(tmp_path, per=4))
    fits(out, columns, ["cost ee [m]", "time [s]", "ws01", "small"])


def test_adapt_and_aggregate_summaries(columns, capsys):
    """Their runs are long (tests/test_adapt.py, tests/test_dagger.py); their tables, filled as they fill them."""
    from kgp.cli.adapt import _summary

    result = SimpleNamespace(out="/a/rather/long/folder/for/the/adapted/model/of/a/cell/kg-cell-adapted.pt",
                             already_done=False, problems=600, solved=597, train_solved=540, oracle_s=1234.5, epochs=40,
                             best_epoch=37, best_val_loss=0.01234, train_s=987.6,
                             work="/a/rather/long/folder/kg-cell.adapt")
    capsys.readouterr()
    print_rows(_summary(result))
    fits(capsys.readouterr().out, columns, ["600 (597 solved, 540 for training)", "40 (best 37, validation 0.01234)"])


def test_a_real_terminal_of_80_columns(tmp_path):
    """``COLUMNS=80 kgp bench ...`` as a user runs it."""
    out = tmp_path / "bench"
    env = dict(os.environ, COLUMNS="80")
    argv = ["bench", "-w", WS02, "--per", "2", "--planners", "none", "--against", "rrtconnect-fast-simplify",
            "rrtconnect-simplify", "--max-time", "0.3", "--jobs", "1", "--out", str(out)]
    done = subprocess.run([sys.executable, "-m", "kgp", *argv], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    fits(done.stdout, 80, rows_and_figures(out, "runs"))
