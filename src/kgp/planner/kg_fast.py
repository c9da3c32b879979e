"""``kg-b-fast``: ``kg-b`` with its query loop compiled (:mod:`kgp.planner.kg_kernel`), one kernel call per query.

The same planner as :class:`kgp.planner.kg.KGPlannerB` (the options, the refusal and the straight motion first, the
steps, the repair, the shortening), with the loop, the network's forward pass, the checks and the repair's projection
in :func:`kgp.planner.kg_kernel.search`, and the shortening in :func:`kgp.planner.kg_kernel.shorten`. What differs:

- motions are answered by rrtconnect-fast's kernel (the checker's answers, with stretches proved free instead of
  every state checked), so ``collision_checks`` counts fewer states;
- the shortcuts draw from a seeded splitmix64 generator (rrtconnect-fast's) instead of numpy's: another path of
  the same kind after a repaired step, the same one for the same seed;
- the time limit is looked at between kernel calls (each about :data:`SLICE` units of work, one call for most
  queries), not before every step and repair; the shortening runs whole unless the limit has passed.

It runs where the checker has kernels (the fast backend with sampled motions: ``kernel_scene()``) and the network
has its compiled forward pass (:meth:`kgp.model.KGNet.compiled_arrays`); elsewhere (the pybullet backend,
certified motions, a torch-only network) and while an observer is set (DAgger), it is ``kg-b``'s Python loop.
Every path goes through :func:`kgp.contract.result.settle` (re-validated end to end), as every planner's.
"""

from __future__ import annotations

import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.query import Claim, Query, plan_query
from kgp.contract.result import PlanResult, PlanStatus, query_problem
from kgp.errors import InputError
from kgp.planner import kg_kernel as kernel
from kgp.planner import rrtconnect_bounds as bounds
from kgp.planner.kg import FAILED, TIMEOUT, KGPlannerB
from kgp.planner.repair import Projector
from kgp.planner.retreat import second_attempt
from kgp.planner.rrtconnect import _limits

#: Units of work (checked states; a forward pass or a gradient call is :data:`kgp.planner.kg_kernel.COSTLY`) one
#: kernel call does before it returns for the clock: about a millisecond.
SLICE = 2048
#: Workspaces whose arrays a planner keeps (:meth:`KGPlannerBFast._arrays`).
KEPT = 64
_REASONS = {kernel.INFEASIBLE: "infeasible prediction at step {}", kernel.STALLED: "both branches stalled at step {}",
            kernel.SPENT: "step budget spent"}


class KGPlannerBFast(KGPlannerB):
    name = "kg-b-fast"

    def __init__(self, model, options=None, **overrides) -> None:
        super().__init__(model, options, **overrides)
        self._kept: dict[int, tuple] = {}
        o, projection = self.options, self.options.repair_options
        self._ints = np.array([o.max_steps, o.targets == "frontier", not o.keep_branch, self._repairs_left(), o.retarget_after,
                               o.repair_steps, o.gauss_newton], dtype=np.int64)
        self._step_rad, self._fractions = projection.step_rad, np.asarray(projection.fractions, dtype=float)

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None) -> PlanResult:
        """:meth:`kgp.planner.kg.NeuralPlanner.plan` (:func:`kgp.contract.query.plan_query`'s steps), the refusal
        and the straight motion asked by the kernel too.

        The first query of a process loads the kernels (:func:`warm`) before its clock starts: numba compiles them
        once per install (~35 s on a loaded 2-core machine), then loads them from its cache (~0.1 s)."""
        global _warmed
        if not _warmed:
            _warmed = warm(checker, self.model, np.stack([checker.robot.lower_array, checker.robot.upper_array]))
        if self.observer is not None or np.shape(start) != (6,) or np.shape(goal) != (6,):
            return super().plan(checker, start, goal, time_limit, seed)
        return plan_query(self.name, checker, start, goal, time_limit, self._compiled, seed, ends_checked=False)

    def _compiled(self, query: Query) -> Claim:
        """The search in kernel calls, the time limit looked at between them; kg-b's Python loop (its ends asked
        first, as :func:`~kgp.contract.query.plan_query` asks them) where it cannot run compiled."""
        checker = query.checker
        arrays = self._arrays(checker)
        if arrays is None:
            return Claim(PlanStatus.REFUSED) if query_problem(checker, query.start, query.goal) else self._solve(query)
        first = self._kernel_search(query, arrays)  # where it failed: again from the moved ends (retreat.py)
        return second_attempt(query, first, self.options.retreat, lambda inner: self._kernel_search(inner, arrays))

    def _kernel_search(self, query: Query, arrays: tuple) -> Claim:
        """The kernel's search between ``query``'s ends (its refusal and straight motion included)."""
        checker = query.checker
        scene, network, penalty, geometry = arrays
        rows = self.options.max_steps + 1
        forward, backward, state = np.empty((rows, 6)), np.empty((rows, 6)), np.zeros(8, dtype=np.int64)
        start, goal = np.ascontiguousarray(query.start), np.ascontiguousarray(query.goal)
        while True:
            counted = kernel.search(start, goal, forward, backward, state, self._ints, self._step_rad, self._fractions, SLICE,
                                    *geometry, *network, *penalty, *scene)
            checker.checks += int(counted)
            if state[0] != kernel.RUNNING:
                break
            if query.elapsed() > self._neural_limit(query):
                return self._unconnected(query, forward, backward, state, geometry, scene, TIMEOUT)
        return self._ended(query, forward, backward, state, geometry, scene)

    def _neural_limit(self, query: Query) -> float:
        """How long [s] the compiled search may run: the whole time limit."""
        return query.time_limit

    def _unconnected(self, query: Query, forward: np.ndarray, backward: np.ndarray, state: np.ndarray, geometry: tuple,
                     scene: tuple, status: PlanStatus) -> Claim:
        """The claim of a search whose branches did not meet: ``status`` (timeout or failed) with its reason."""
        calls, rounds = int(state[3]), int(state[4])
        if status == TIMEOUT:
            return Claim(TIMEOUT, network_calls=calls, repair_rounds=rounds)
        return Claim(FAILED, reason=_REASONS[int(state[0])].format(calls), network_calls=calls, repair_rounds=rounds)

    def _ended(self, query: Query, forward: np.ndarray, backward: np.ndarray, state: np.ndarray, geometry: tuple,
               scene: tuple) -> Claim:
        """The claim of a search that has ended (``state[0]``), shortened."""
        calls, rounds, code = int(state[3]), int(state[4]), int(state[0])
        if code == kernel.REFUSED:  # plan_query names the end (query_problem) and counts its checks
            return Claim(PlanStatus.REFUSED, reason="an end is outside the limits or in collision")
        if code == kernel.STRAIGHT:
            return Claim(waypoints=np.stack([query.start, query.goal]))
        if code != kernel.CONNECTED:
            return self._unconnected(query, forward, backward, state, geometry, scene, FAILED)
        path = np.concatenate([forward[:state[1]], backward[:state[2]][::-1]])
        t0 = time.perf_counter()
        path = self._shortened(query.checker, path, rounds, query.seed, query.deadline, geometry, scene)
        return Claim(waypoints=path, network_calls=calls, repair_rounds=rounds, simplification_time_s=time.perf_counter() - t0)

    def _shortened(self, checker: CollisionChecker, path: np.ndarray, rounds: int, seed: int | None, deadline: float,
                   geometry: tuple, scene: tuple) -> np.ndarray:
        """:meth:`KGPlannerB._shorten`'s modes in one kernel call; the path as it is once ``deadline`` has passed."""
        mode = self.options.shorten
        if mode == "none" or time.perf_counter() > deadline:
            return path
        shortcuts = self.options.shortcut_attempts if mode == "shortcut" and rounds else 0
        short, counted = kernel.shorten(path, shortcuts, (seed or 0) % 2**63, *geometry, *scene)
        checker.checks += int(counted)
        return short

    def _arrays(self, checker: CollisionChecker) -> tuple | None:
        """(the packed scene, the network's arrays, the penalty's, (lower, upper, resolution, levers, relative)) for
        :func:`kgp.planner.kg_kernel.search`; None where the loop cannot run compiled (the module docstring).

        The obstacles' corners, the repair's spheres and, without the worker's arm, the network's plan are kept per
        workspace (:data:`KEPT` of them): a benchmark that cycles through workspaces would otherwise rebuild them
        at every query (~0.6 ms, measured); the arm's parts follow its pose at every query."""
        compiled = getattr(self.model, "compiled_arrays", None)
        scene = checker.kernel_scene()
        if scene is None or compiled is None or checker.robot.dof != 6:
            return None
        workspace, arm = checker.workspace, checker.human_joints
        human = None
        if getattr(self.model, "human_nodes", 0):
            if arm is None:
                raise InputError("this model was trained with a human arm; the workspace has none in view")
            human = arm
        version = self.model.weights_version()
        kept = self._kept.get(id(workspace))
        if kept is None or kept[0] is not workspace or kept[1] is not checker.robot or kept[2] != version:
            if len(self._kept) >= KEPT:
                self._kept.clear()
            corners = workspace.corners()
            static = None if human is not None else compiled(corners, None, 2)
            kept = self._kept[id(workspace)] = (workspace, checker.robot, version, corners,
                                                Projector(checker, self.options.repair_options), static)
        network = kept[5] if human is None else compiled(kept[3], human, 2)
        if network is None:
            return None
        lower, upper, _ = _limits(checker)
        levers, relative = bounds.levers(checker, scene)
        return scene, network, kept[4].kernel_arguments(arm), (lower, upper, float(checker.resolution), levers, relative)


#: Whether this process has loaded the kernels (:meth:`KGPlannerBFast.plan`).
_warmed = False


def warm(checker: CollisionChecker, model, q: np.ndarray) -> bool:
    """One call of each of kg-b-fast's kernels (numba loads or compiles them at their first call), from ``q[0]`` to
    ``q[1]`` ((2, 6) [rad]); whether they ran: not where the loop cannot run compiled (or the model needs an arm the
    checker does not see). ``checker.checks`` is left as it was."""
    planner = KGPlannerBFast(model, max_steps=1)
    try:
        arrays = planner._arrays(checker)
    except InputError:
        return False
    if arrays is None:
        return False
    scene, network, penalty, geometry = arrays
    q = np.ascontiguousarray(q, dtype=float)
    kernel.search(q[0], q[1], np.empty((2, 6)), np.empty((2, 6)), np.zeros(8, dtype=np.int64), planner._ints,
                  planner._step_rad, planner._fractions, SLICE, *geometry, *network, *penalty, *scene)
    kernel.shorten(q, 1, 0, *geometry, *scene)
    return True
