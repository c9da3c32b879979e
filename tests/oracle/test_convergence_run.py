"""The oracle's convergence stop (``--converge``): validated, recorded in the file, part of what a resume must match."""

from __future__ import annotations

import shutil
from dataclasses import replace

import h5py
import pytest

from kgp.cli import _run
from kgp.cli.oracle import DEFAULT_CONVERGE, DEFAULT_CONVERGE_TIME_S, DEFAULT_TIME_S
from kgp.contract.convergence import Convergence
from kgp.errors import FormatError, SettingsMismatchError
from kgp.oracle.dataset import read_dataset
from kgp.oracle.run import resolve_workspaces, run_oracle

from .conftest import FAST

#: A rule that ends a solve about 20 ms after its first path, under a budget a fixed run would spend whole.
RULE, BUDGET = "0.9:0.02", 2.0


@pytest.fixture(scope="module")
def converged_run(tmp_path_factory):
    """Two ws01 problems planned with RULE under BUDGET, jobs=1."""
    out = tmp_path_factory.mktemp("converge") / "o.h5"
    run_oracle(out, resolve_workspaces(["1"]), 2, replace(FAST, time_limit_s=BUDGET, converge=RULE), jobs=1)
    return out


def test_the_rule_is_recorded_and_it_ended_the_solves(converged_run):
    data = read_dataset(converged_run)
    assert data.settings.converge == RULE and data.settings.convergence == Convergence(0.9, 0.02)
    with h5py.File(converged_run) as f:
        assert f.attrs["converge"] == RULE
    solved = data.planning_time_s[data.solved]
    # a fixed budget spends all of BUDGET on every solve; the rule stops ~20 ms after the first path
    assert len(solved) and solved.min() < 0.5 * BUDGET


@pytest.mark.parametrize("other", ["off", "0.9:0.05", "0.5:0.02"])
def test_resuming_with_another_rule_is_refused(converged_run, tmp_path, other):
    out = tmp_path / "o.h5"
    shutil.copy(converged_run, out)
    with pytest.raises(SettingsMismatchError, match=f"converge '{RULE}' there, '{other}' now"):
        run_oracle(out, resolve_workspaces(["1"]), 3, replace(FAST, time_limit_s=BUDGET, converge=other), jobs=1)
    assert len(read_dataset(out)) == 2


def test_the_same_rule_spelt_otherwise_resumes(converged_run, tmp_path):
    out = tmp_path / "o.h5"
    shutil.copy(converged_run, out)
    summary = run_oracle(out, resolve_workspaces(["1"]), 2, replace(FAST, time_limit_s=BUDGET, converge="0.90:0.020"), jobs=1)
    assert summary.total == 2 and summary.planned == 0


def test_a_file_from_before_the_option_reads_as_off_and_resumes_only_so(converged_run, tmp_path):
    out = tmp_path / "old.h5"
    shutil.copy(converged_run, out)
    with h5py.File(out, "r+") as f:
        del f.attrs["converge"]
        f.attrs["time_limit_s"] = FAST.time_limit_s
    assert read_dataset(out).settings.converge == "off" and read_dataset(out).settings.convergence is None
    with pytest.raises(SettingsMismatchError, match="converge 'off' there"):
        run_oracle(out, resolve_workspaces(["1"]), 2, replace(FAST, converge=RULE), jobs=1)
    assert run_oracle(out, resolve_workspaces(["1"]), 2, FAST, jobs=1).planned == 0


def test_a_damaged_rule_in_a_file_is_a_format_error(converged_run, tmp_path):
    out = tmp_path / "bad.h5"
    shutil.copy(converged_run, out)
    with h5py.File(out, "r+") as f:
        f.attrs["converge"] = "0.9:-1"
    with pytest.raises(FormatError, match="root attribute 'converge'"):
        read_dataset(out)


def kgp(capsys, *argv) -> tuple[int, str, str]:
    capsys.readouterr()
    code = _run([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize(
    ("value", "match"),
    [("fast", "REL:WINDOW"), ("0.01:x", "must be numbers"), ("1.5:0.1", "REL must be a fraction in [0, 1)"),
     ("0.01:0", "WINDOW must be a number of seconds"), ("nan:0.1", "REL must be a fraction"),
     ("0.01:inf", "WINDOW must be a number of seconds")],
)
def test_bad_values_are_one_line_exit_2_and_leave_nothing(capsys, tmp_path, value, match):
    code, _, err = kgp(capsys, "oracle", "--workspaces", "1", "--per", "1", "--out", tmp_path / "o.h5", "--converge", value)
    assert code == 2 and err.startswith("kgp: error: ") and len(err.splitlines()) == 1 and match in err, err
    assert list(tmp_path.iterdir()) == []


def test_a_first_solution_planner_takes_no_rule_and_defaults_to_off(capsys, tmp_path):
    code, _, err = kgp(capsys, "oracle", "--workspaces", "1", "--per", "0", "--planner", "rrt", "--out", tmp_path / "o.h5",
                       "--converge", "0.01:0.1")
    assert code == 2 and "needs an anytime planner" in err and len(err.splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []
    cases = (("rrt", [], "off", DEFAULT_TIME_S), ("rrtstar", [], DEFAULT_CONVERGE, DEFAULT_CONVERGE_TIME_S),
             ("rrtstar", ["--converge", "off"], "off", DEFAULT_TIME_S))  # off: exactly the defaults before the option
    for k, (planner, extra, rule, budget) in enumerate(cases):
        out = tmp_path / f"{k}.h5"
        assert kgp(capsys, "oracle", "--workspaces", "1", "--per", "0", "--planner", planner, "--out", out, *extra)[0] == 0
        settings = read_dataset(out).settings
        assert settings.converge == rule and settings.time_limit_s == budget
        code, info, _ = kgp(capsys, "oracle", "info", out)
        assert code == 0 and f"{budget:g} s" in info and f"converge {rule}" in info, info
