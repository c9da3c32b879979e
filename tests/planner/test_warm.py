"""warm_up loads every compiled kernel a timed query may call: after it, each of rrtconnect-fast's kernels
(the search, and the shortening kg-hybrid's gap and the *-simplify planners call) has a compiled signature,
so no query's clock pays a compilation (a kg-hybrid gap once took 102 s of a 0.2 s limit that way)."""

from __future__ import annotations

from kgp.planner import rrtconnect_kernel, rrtconnect_shorten
from kgp.planner.warm import warm_up


def test_warm_up_compiles_the_search_and_the_shortening(make_workspace, make_checker):
    checker = make_checker(make_workspace(), backend="fast")
    before = checker.checks
    warm_up(checker)
    assert checker.checks == before
    assert rrtconnect_shorten.shorten.signatures
    compiled = [f for f in vars(rrtconnect_kernel).values() if hasattr(f, "signatures") and f.signatures]
    assert compiled
