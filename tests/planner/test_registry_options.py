"""``KEY=VALUE`` planner options (kgp.planner.registry.parse_options): every registered planner's fields, typed."""

from __future__ import annotations

import dataclasses

import pytest

from kgp.errors import InputError
from kgp.planner.models import resolve_model
from kgp.planner.registry import entry, make_planner, make_replanner, parse_options, planner_names


@pytest.mark.parametrize("name", planner_names())
def test_each_option_s_default_read_back_from_its_text_is_itself(name):
    chosen = entry(name)
    for field in dataclasses.fields(chosen.options):
        if field.name == "name":
            continue
        value = chosen.defaults.get(field.name, field.default)
        text = "none" if value is None else str(value).lower() if isinstance(value, bool) else str(value)
        parsed = parse_options(name, [f"{field.name}={text}"])
        assert parsed == {field.name: value} and type(parsed[field.name]) is type(value), (name, field.name)


def test_values_are_read_as_their_field_s_type_and_reach_the_planner():
    options = parse_options("kg-b", ["retreat=0", "keep_branch=true", "max_steps=100", " targets = frontier "])
    assert options == {"retreat": 0.0, "keep_branch": True, "max_steps": 100, "targets": "frontier"}
    assert isinstance(options["retreat"], float)
    planner = make_planner("kg-b", model=resolve_model("kg-static", "ur5e"), **options)
    assert planner.options.retreat == 0.0 and planner.options.keep_branch and planner.options.max_steps == 100
    assert parse_options("rrtconnect-fast", ["reach=none", "iterations=5", "swept=off"]) == {
        "reach": None, "iterations": 5, "swept": False}


@pytest.mark.parametrize("items, needle", [
    (["retreat"], "KEY=VALUE"),
    (["=1"], "KEY=VALUE"),
    (["foo=1"], "does not take foo; allowed:"),
    (["max_steps=1.5"], "takes an integer"),
    (["retreat=far"], "takes a number"),
    (["keep_branch=maybe"], "takes true or false"),
    (["reach=1"], "does not take reach"),
])
def test_bad_texts_are_refused_in_one_line(items, needle):
    with pytest.raises(InputError, match=needle):
        parse_options("kg-b", items)


def test_the_replanner_turns_kg_b_s_moved_end_searches_off_unless_asked():
    model = resolve_model("kg-static", "ur5e")
    assert make_planner("kg-b", model=model).options.retreat > 0
    for name in ("kg-b", "kg-b-fast", "kg-b-lsc"):
        assert make_replanner(name, model=model).options.retreat == 0.0
    assert make_replanner("kg-b", model=model, retreat=0.2).options.retreat == 0.2
    assert make_replanner("kg-hybrid", model=model).options.retreat == 0.0
    assert make_replanner("rrtconnect-fast").name == "rrtconnect-fast"  # a planner without the option as it is
