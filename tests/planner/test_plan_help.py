"""``kgp plan --help``, ``kgp bench --help``, ``kgp simulate --help`` and ``kgp aggregate --help`` name their
planners from :mod:`kgp.planner.catalog` (the registry loads torch, too slow for every ``--help``); the catalog
matches the registry (tests/planner/test_catalog.py), so the help names every registered planner."""

from __future__ import annotations

import re
import typing

from kgp.cli import aggregate, bench, simulate
from kgp.cli.plan import PlannerName
from kgp.contract.ompl import PLANNERS
from kgp.planner.registry import planner_names


def _named(text: str) -> set[str]:
    return set(re.findall(r"[a-z][a-z*-]*[a-z]", text))


def _help(function, option: str) -> str:
    return typing.get_type_hints(function, include_extras=True)[option].__metadata__[0].help


def test_the_planner_option_names_every_registered_planner():
    missing = [name for name in planner_names() if name not in _named(PlannerName.__metadata__[0].help)]
    assert not missing, f"kgp plan --help does not name {missing}"
    missing = [name for name in planner_names() if name not in _named(_help(simulate.simulate, "planner"))]
    assert not missing, f"kgp simulate --help does not name {missing}"


def test_the_bench_options_name_every_planner_on_their_side():
    for option, needs_model in (("planners", True), ("against", False)):
        missing = [name for name in planner_names(needs_model=needs_model) if name not in _named(_help(bench.bench, option))]
        assert not missing, f"kgp bench --{option}'s help does not name {missing}"
    rolled = _named(_help(aggregate.aggregate, "planner"))
    assert set(planner_names(needs_model=True)) <= rolled


def test_the_oracle_option_names_every_ompl_planner():
    from kgp.cli import oracle

    assert set(PLANNERS) <= _named(_help(oracle.oracle, "planner"))
