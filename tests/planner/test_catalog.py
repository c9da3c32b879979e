"""kgp.planner.catalog (what --help and docs read without importing a planner) against the registry (what builds
them): the same planners in the same order, each family's contract as the registry enforces it."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from kgp.contract.ompl import PLANNERS
from kgp.errors import InputError
from kgp.planner import catalog
from kgp.planner.kg import KGOptions
from kgp.planner.registry import entry, make_planner, needs_model, planner_names
from standin import StepToward

DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_the_catalog_names_the_registered_planners_in_order():
    assert catalog.names() == planner_names()
    assert catalog.names(needs_model=True) == planner_names(needs_model=True)
    assert catalog.names(needs_model=False) == planner_names(needs_model=False)
    for name in planner_names():
        assert entry(name).info is catalog.info(name)


def test_each_family_declares_its_contract():
    for name in planner_names():
        chosen = entry(name)
        assert chosen.needs_model == (chosen.options is KGOptions) == (chosen.family is catalog.NEURAL)
        fields = {f.name for f in dataclasses.fields(chosen.options)} - {"name"}
        assert set(chosen.option_names) == fields | ({"options"} if chosen.needs_model else set())
        if name in PLANNERS:  # OMPL's own: the anytime flag and the description are kgp.contract.ompl's
            assert chosen.family is catalog.OMPL and chosen.anytime == PLANNERS[name].anytime
            assert chosen.help == f"OMPL {PLANNERS[name].description}"
        assert not chosen.anytime or chosen.family.stoppable  # the margin rule stops an anytime solve through OMPL


def test_every_planner_builds_with_its_defaults_and_one_simplify_default():
    """A planner returns the path it found unless it is a *-simplify pipeline, in every family (kgp plan and
    kgp simulate used to disagree for rrtconnect)."""
    for name in planner_names():
        planner = make_planner(name, model=StepToward())  # a planner that needs no model ignores it
        assert planner.name == name
        if "simplify" in entry(name).option_names:
            assert planner.simplify == catalog.info(name).simplifies, name
        else:
            assert not catalog.info(name).simplifies


def test_the_neural_variants_carry_their_own_defaults():
    """kg-b-paper, kg-a-paper, kg-b-lsc and kg-hybrid are what their classes say, built by the registry or not."""
    expected = {"kg-b-paper": {"repair": False, "max_steps": 50, "shorten": "none"},
                "kg-a-paper": {"repair": False, "max_steps": 50}, "kg-b-lsc": {"retreat": 0.3, "shorten": "contract"},
                "kg-hybrid": {"max_steps": 50, "repair_budget": 10}, "kg-b": {"retreat": 0.3}, "kg-b-fast": {"retreat": 0.3},
                "kg-a": {}}
    for name, values in expected.items():
        cls = entry(name).factory
        assert dict(cls.defaults) == values and entry(name).defaults == values
        direct, built = cls(StepToward()).options, make_planner(name, model=StepToward()).options
        assert direct == built == KGOptions(**values)
    assert make_planner("kg-hybrid", model=StepToward(), max_steps=7).options.max_steps == 7


def test_every_family_refuses_an_option_it_does_not_take_alike():
    for name in planner_names():
        allowed = ", ".join(entry(name).option_names)
        with pytest.raises(InputError, match=rf"^planner '{name}' does not take colour; allowed: {allowed}$"):
            make_planner(name, model=StepToward(), colour=1)
    with pytest.raises(InputError, match="needs a model"):
        make_planner("kg-b")
    with pytest.raises(InputError, match="unknown planner 'kg-c'; allowed: kg-a, kg-b"):
        needs_model("kg-c")


def test_the_catalog_and_the_cli_import_no_planner():
    """--help must stay fast: the catalog is read without torch, numba or OMPL."""
    code = "import sys, kgp.cli, kgp.planner.catalog; print(sorted({m.split('.')[0] for m in sys.modules} & {'torch', 'numba', 'ompl'}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_docs_bench_holds_the_planner_table_as_the_catalog_prints_it():
    """Regenerate: python -c "from kgp.planner.catalog import markdown_table; print(markdown_table())"."""
    assert catalog.markdown_table() in (DOCS / "bench.md").read_text()
