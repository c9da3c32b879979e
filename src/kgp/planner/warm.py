"""First use paid before timing: every compiled kernel a planning query may call, loaded once.

numba compiles a kernel at its first call (seconds the first time after an install or an
upgrade, before its on-disk cache exists; ~0.4 s from the cache), torch builds its first
graph lazily, and OMPL's import is slow. A query timed before that spends its limit on
loading: a fresh install's first ``kgp demo`` gave kg-b 1 of 4 queries at a 1.9 s median
before this existed. The benchmark's workers, ``kgp plan`` and ``kgp demo`` call
:func:`warm_up` before their first timed query."""

from __future__ import annotations

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.ompl import import_ompl
from kgp.errors import InputError


def warm_up(checker: CollisionChecker, model=None) -> CollisionChecker:
    """One call of every checker kernel, of the network (``model``: what ``resolve_model`` returns,
    or None for the OMPL planners alone) and of the repair's kernels; counts nothing on ``checker``
    that a caller reads afterwards (its ``checks`` are reset). Returns ``checker``."""
    import_ompl()  # the same quiet import the planners use
    checker.warm_up()
    before = checker.checks
    q = checker.robot.sample(np.random.default_rng(0), 2)
    checker.is_valid_batch(q)
    checker.is_motion_valid(q[0], q[1])
    checker.is_motion_valid_batch(q, q[::-1])
    if checker.kernel_scene() is not None:  # rrtconnect-fast's search kernel
        import time

        from kgp.planner.rrtconnect import search, shorten

        search(checker, q[0], q[1], 1.0, iterations=1)
        shorten(checker, np.stack([q[0], q[1], q[0]]), 0, time.perf_counter() + 60.0, attempts=1)  # kg-hybrid's gap
    if model is not None:
        corners = checker.workspace.corners()
        humans = getattr(model, "human_nodes", 0)
        if humans:  # a model trained with the worker's arm needs its joints
            model.predict(q, q, corners, human=np.zeros((humans, 3)))
        else:
            model.predict(q, q, corners)
        from kgp.planner.repair import Projector, RepairOptions

        try:  # the repair's kernels; a robot the repair refuses never gets a repairing planner
            Projector(checker, RepairOptions()).penalty_and_gradient(q)
        except InputError:
            pass
    checker.checks = before
    return checker
