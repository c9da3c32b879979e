"""The planner registry: the one module that knows every planner, neural, OMPL and compiled.

Planners never import it (the imports point one way: registry -> planners ->
:mod:`kgp.contract`); the CLI, the benchmark and simulation pick planners by
name here. Each entry declares its family's contract (:class:`PlannerEntry`): the
options dataclass whose fields are the keywords it takes, whether it needs a model,
whether it is anytime or takes OMPL's stop hooks, and its defaults. Names, families and
descriptions come from :mod:`kgp.planner.catalog` (which ``--help`` reads without
importing any planner); a new planner is a line there and one :func:`register` call here.

One simplify default for every family: a planner returns its path as it found it
(``simplify=False``); the ``*-simplify`` entries are the simplified pipelines.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from kgp.contract.ompl import PLANNERS
from kgp.contract.result import Planner
from kgp.errors import InputError
from kgp.planner import catalog, hybrid, hybrid_fast, kg, kg_fast
from kgp.planner.catalog import Family, PlannerInfo
from kgp.planner.ompl_planners import OmplOptions, make_moveit_pipeline, make_ompl_planner
from kgp.planner.rrtconnect import FastRRTConnect, make_fast_rrtconnect, make_fast_rrtconnect_simplify

#: Fields of an options dataclass that name the planner instead of setting it.
_IDENTITY = ("name",)


@dataclass(frozen=True)
class PlannerEntry:
    """A registered planner and its family's contract.

    Attributes:
        info: its name, family, description (:class:`kgp.planner.catalog.PlannerInfo`).
        factory: builds the planner: ``factory(model=..., **options)`` where the family needs a
            model, else ``factory(**options)``; the entry's ``defaults`` come first.
        options: the family's options dataclass (``KGOptions``, ``OmplOptions``, ``FastRRTConnect``):
            its fields are the keywords :func:`make_planner` passes on; any other is refused.
        defaults: this planner's option values where they differ from the dataclass's.
    """

    info: PlannerInfo
    factory: Callable[..., Planner]
    options: type
    defaults: Mapping[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.info.name

    @property
    def family(self) -> Family:
        return self.info.family

    @property
    def needs_model(self) -> bool:
        return self.info.family.needs_model

    @property
    def anytime(self) -> bool:
        return self.info.anytime

    @property
    def help(self) -> str:
        return self.info.description

    @property
    def option_names(self) -> tuple[str, ...]:
        """The keywords this planner takes, sorted (a neural planner also takes a whole ``options=KGOptions(...)``)."""
        names = {f.name for f in dataclasses.fields(self.options)} - set(_IDENTITY)
        return tuple(sorted(names | ({"options"} if self.needs_model else set())))


_REGISTRY: dict[str, PlannerEntry] = {}


def register(name: str, factory: Callable[..., Planner], options: type, defaults: Mapping[str, Any] | None = None) -> None:
    """Make ``factory`` available as ``name``, a planner of :mod:`kgp.planner.catalog` (its family, description).

    ``defaults`` (default: the factory's own ``defaults`` mapping, as the neural classes declare them) are passed
    first, the caller's options over them."""
    described = catalog.info(name)
    if described is None:
        raise ValueError(f"planner {name!r} is not in kgp.planner.catalog")
    own = getattr(factory, "defaults", {}) if defaults is None else defaults
    _REGISTRY[name] = PlannerEntry(described, factory, options, dict(own))


def planner_names(needs_model: bool | None = None) -> list[str]:
    """Registered names, in registration order (only those that need a model, or only those that do not, when asked)."""
    return [n for n, e in _REGISTRY.items() if needs_model is None or e.needs_model == needs_model]


def needs_model(name: str) -> bool:
    """Whether planner ``name`` is built with a network (InputError for an unknown name)."""
    return entry(name).needs_model


def entry(name: str) -> PlannerEntry:
    """The registered planner ``name``, or InputError listing the allowed names."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise InputError(f"unknown planner {name!r}; allowed: {', '.join(_REGISTRY)}") from None


def make_planner(name: str, model=None, **options) -> Planner:
    """The planner registered as ``name`` with ``options`` over its defaults; ``model`` is the network of a planner
    that needs one (ignored by the others, so a caller need not ask which it builds).

    Raises:
        InputError: an unknown name, a planner that needs a model without one, or an option it does not take.
    """
    chosen = entry(name)
    unknown = sorted(set(options) - set(chosen.option_names))
    if unknown:
        raise InputError(f"planner {name!r} does not take {', '.join(unknown)}; allowed: {', '.join(chosen.option_names)}")
    given = {**chosen.defaults, **options}
    if not chosen.needs_model:
        return chosen.factory(**given)
    if model is None:
        raise InputError(f"planner {name!r} needs a model (--model)")
    return chosen.factory(model=model, **given)


def make_replanner(name: str, model=None, **options) -> Planner:
    """The planner ``name`` as a dynamic cell re-plans with it (``kgp simulate``, ``kgp bench --dynamic``): kg-b's
    searches from moved ends off where the caller does not set ``retreat``. A re-plan that fails should fail within
    milliseconds so that the loop plans again against the arm's next pose; the moved-end searches spend the re-plan's
    budget instead (measured on tests/simulate/test_timed.py's crossing hand, timed: a failing re-plan 11 ms without
    them, 32 ms with them, and the goal reached at 3.6 s against 4.3-7.6 s or not within the 8 s episode)."""
    if "retreat" in entry(name).option_names and "retreat" not in options:
        options = {**options, "retreat": 0.0}
    return make_planner(name, model=model, **options)


#: Option types a ``KEY=VALUE`` text can set (:func:`parse_options`), by their annotation's name, and their names.
_TEXT_TYPES: dict[str, Callable[[str], Any]] = {"int": int, "float": float, "str": str}
_TYPE_WORDS = {"int": "an integer", "float": "a number", "str": "a word", "bool": "true or false"}


def _boolean(text: str) -> bool:
    if text.lower() in ("true", "yes", "1", "on"):
        return True
    if text.lower() in ("false", "no", "0", "off"):
        return False
    raise ValueError(text)


def parse_options(name: str, items) -> dict[str, Any]:
    """Planner ``name``'s options from ``KEY=VALUE`` texts (``kgp plan --option``), each value read as its field's
    type (``int``, ``float``, ``bool``: true/false, ``str``; ``none`` where the field may be None); the planner's
    own checks of the values run when it is built (:func:`make_planner`).

    Raises:
        InputError: a text without ``=``, an option the planner does not take, a value not of its type.
    """
    chosen = entry(name)
    fields = {f.name: f for f in dataclasses.fields(chosen.options) if f.name not in _IDENTITY}
    options: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key, text = key.strip(), text.strip()
        if not sep or not key:
            raise InputError(f"--option takes KEY=VALUE, got {item!r}")
        if key not in fields:
            raise InputError(f"planner {name!r} does not take {key}; allowed: {', '.join(sorted(fields))}")
        kinds = [kind.strip() for kind in str(fields[key].type).split("|")]
        if "None" in kinds and text.lower() == "none":
            options[key] = None
            continue
        kind = next(kind for kind in kinds if kind != "None")
        read = _boolean if kind == "bool" else _TEXT_TYPES.get(kind)
        if read is None:  # pragma: no cover - every option field is one of the types above
            raise InputError(f"option {key} cannot be set from text")
        try:
            options[key] = read(text)
        except ValueError:
            raise InputError(f"option {key} of planner {name!r} takes {_TYPE_WORDS[kind]}, got {text!r}") from None
    return options


for _cls in (kg.KGPlannerA, kg.KGPlannerB, kg_fast.KGPlannerBFast, kg.KGPlannerBContracted, hybrid.KGHybrid,
             hybrid_fast.KGHybridFast, kg.KGPlannerAPaper, kg.KGPlannerBPaper):
    register(_cls.name, _cls, kg.KGOptions)
for _name in PLANNERS:
    register(_name, lambda n=_name, **options: make_ompl_planner(n, **options), OmplOptions)
register("rrtconnect-simplify", lambda **options: make_moveit_pipeline("rrtconnect-simplify", "rrtconnect", **options),
         OmplOptions, {"simplify": True})
register("rrtconnect-fast", make_fast_rrtconnect, FastRRTConnect)
register("rrtconnect-fast-simplify", make_fast_rrtconnect_simplify, FastRRTConnect, {"simplify": True})
