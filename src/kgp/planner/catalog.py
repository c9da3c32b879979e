"""Every registered planner's name, family and one-line description, without importing any planner.

:mod:`kgp.planner.registry` builds the planners and imports all of them (torch, numba, OMPL: seconds);
``--help`` texts and docs need only the names, so they read them here (``kgp --help`` stays fast).
The registry takes each entry's description and family from this table, and
``tests/planner/test_catalog.py`` checks that the two name the same planners.

A planner family's contract (what every planner of it takes and does) is a :class:`Family`;
the options dataclass of each family is the registry's (:class:`kgp.planner.registry.PlannerEntry`).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Family:
    """What every planner of a family takes and does.

    Attributes:
        name: ``neural``, ``ompl`` or ``compiled``.
        needs_model: built with a network (``make_planner(name, model=...)``).
        stoppable: its ``plan`` also takes OMPL's hooks ``stop`` (polled during the solve) and ``configure``
            (called with the fresh OMPL planner): the benchmark's margin rule needs them.
        summary: one line for docs.
    """

    name: str
    needs_model: bool
    stoppable: bool
    summary: str


NEURAL = Family("neural", needs_model=True, stoppable=False,
                summary="KG-Planner and its variants: the network predicts, the checker decides (kgp.planner.kg)")
OMPL = Family("ompl", needs_model=False, stoppable=True,
              summary="OMPL's geometric planners in the checker's joint space (kgp.contract.ompl)")
COMPILED = Family("compiled", needs_model=False, stoppable=False,
                  summary="kgp's RRTConnect compiled on the fast checker's kernels (kgp.planner.rrtconnect)")
FAMILIES = (NEURAL, OMPL, COMPILED)


@dataclass(frozen=True)
class PlannerInfo:
    """One registered planner, as ``--help`` and docs name it.

    Attributes:
        name: the registry name (``kg-b``, ``rrtstar`` ...).
        family: its :class:`Family`.
        anytime: more time keeps improving its path (RRT*, BIT*, Informed RRT*): the benchmark runs it under
            the margin rule; the others return their first path.
        simplifies: its path is shortened after it is found, always (the ``*-simplify`` pipelines; the neural
            planners' own contraction and shortcuts are part of them, not counted here).
        description: one line for ``--help`` texts and docs.
    """

    name: str
    family: Family
    anytime: bool
    simplifies: bool
    description: str


def _entries() -> tuple[PlannerInfo, ...]:
    n, o, c = NEURAL, OMPL, COMPILED
    rows = (
        ("kg-a", n, False, False, "KG-Planner A (single-directional) with repair of infeasible predictions"),
        ("kg-b", n, False, False,
         "KG-Planner B (bi-directional) with repair of infeasible predictions, searches again from ends moved out along the tool's axis (or a cone about it), up, in or down, contraction and shortcuts"),
        ("kg-b-fast", n, False, False,
         "kg-b with its query loop compiled (numba, the fast checker's kernels; kg-b's Python loop elsewhere)"),
        ("kg-b-lsc", n, False, False, "kg-b with lazy states contraction only (no shortcuts)"),
        ("kg-hybrid", n, False, False, "kg-b's expansion keeping either branch, RRTConnect for the gap, contraction"),
        ("kg-hybrid-fast", n, False, False,
         "kg-hybrid with kg-b-fast's compiled search and rrtconnect-fast for the gap (kg-hybrid elsewhere)"),
        ("kg-a-paper", n, False, False, "KG-Planner A as in the paper (no repair)"),
        ("kg-b-paper", n, False, False, "KG-Planner B, the paper's Algorithm 1 as written (no repair)"),
        ("rrtstar", o, True, False, "OMPL RRT* (Karaman & Frazzoli 2011), the oracle"),
        ("rrt", o, False, False, "OMPL RRT (LaValle 1998): first path found"),
        ("rrtconnect", o, False, False, "OMPL bidirectional RRT-Connect: first path found"),
        ("bfmt", o, False, False, "OMPL bidirectional FMT* (Starek et al. 2015), fixed sample batch"),
        ("bitstar", o, True, False, "OMPL BIT* (Gammell et al. 2015)"),
        ("informed-rrtstar", o, True, False, "OMPL Informed RRT* (Gammell et al. 2014)"),
        ("rrtconnect-simplify", o, False, True,
         "OMPL RRTConnect, then OMPL's path simplification in the time left: MoveIt's default pipeline"),
        ("rrtconnect-fast", c, False, False,
         "RRTConnect compiled (numba, the fast checker's kernels): OMPL's algorithm, one call per query"),
        ("rrtconnect-fast-simplify", c, False, True,
         "rrtconnect-fast, then kgp's contraction and shortcuts, compiled: the like of rrtconnect-simplify"),
    )
    return tuple(PlannerInfo(*row) for row in rows)


#: Every registered planner, in registration order (the neural ones first).
PLANNERS: tuple[PlannerInfo, ...] = _entries()
_BY_NAME = {p.name: p for p in PLANNERS}


def names(needs_model: bool | None = None) -> list[str]:
    """Registered names in order; only those that need a model (True) or only those that do not (False) when asked."""
    return [p.name for p in PLANNERS if needs_model is None or p.family.needs_model == needs_model]


def info(name: str) -> PlannerInfo | None:
    """The catalog's entry ``name``, or None (the registry says what is allowed)."""
    return _BY_NAME.get(name)


def help_list(needs_model: bool | None = None) -> str:
    """The names for an option's ``--help``: ``kg-a, kg-b, ...`` (the descriptions are in docs/bench.md's table)."""
    return ", ".join(names(needs_model))


#: The header of :func:`markdown_table` (docs/bench.md, "Planners").
TABLE_HEADER = "| Planner | Family | Needs a model | Anytime | Simplified | What it is |\n|---|---|---|---|---|---|"


def markdown_table() -> str:
    """The planner table of docs/bench.md ("Planners"), one row per registered planner.

    Regenerate it with ``python -c "from kgp.planner.catalog import markdown_table; print(markdown_table())"``;
    ``tests/planner/test_catalog.py`` checks that the doc holds it as printed here."""

    def yes(flag: bool) -> str:
        return "yes" if flag else "no"

    rows = [f"| `{p.name}` | {p.family.name} | {yes(p.family.needs_model)} | {yes(p.anytime)} | {yes(p.simplifies)} "
            f"| {p.description} |" for p in PLANNERS]
    return "\n".join([TABLE_HEADER, *rows])
