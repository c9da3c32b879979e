"""Stopping an anytime planner once its best cost has converged.

RRT*, Informed RRT* and BIT* keep improving their path for as long as they run, and
a wall-clock budget (the oracle's ``--time``) spends most of itself on improvements
too small to survive the path simplification that follows. :class:`Convergence`
ends the solve once the best cost has stopped falling: after the first exact
solution, as soon as the best cost fell by at most a fraction ``rel`` over the last
``window_s`` seconds. The budget stays the upper bound. docs/oracle.md ("Stopping
at convergence") has the measurement behind the oracle's default.

A rule is a value (:class:`Convergence`, frozen, validated); each solve gets its own
:class:`ConvergenceWatch`, which is both OMPL's termination condition (a callable)
and the ``configure`` hook that hands it the planner whose ``bestCost()`` it reads.
OMPL polls the condition once per planner iteration (a few microseconds with the
fast checker), so the watch reads the clock on every poll but the planner's best
cost only every ``poll_s``.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass

from kgp.errors import InputError

#: Longest convergence window [s] (the oracle's budget is at most an hour too).
MAX_WINDOW_S = 3600.0
#: Default interval between two reads of the planner's best cost [s].
POLL_S = 0.005
#: The spelling of "no convergence stop" (a fixed budget) on the command line and in files.
OFF = "off"


class ConvergenceError(InputError):
    """A convergence rule (``REL:WINDOW``) is malformed or out of range."""


@dataclass(frozen=True)
class Convergence:
    """Stop an anytime solve once its best cost has converged.

    The solve stops at the first poll at time ``t`` (seconds into the solve) with
    ``t >= t_first + window_s`` and ``c(t - window_s) - c(t) <= rel * c(t - window_s)``,
    where ``t_first`` is when the planner first held an exact solution and ``c(t)`` its
    best cost at ``t`` (OMPL's optimisation objective: joint-space length [rad] by
    default). It never stops before a first exact solution, and it never extends the
    budget: the caller's time limit still ends the solve.

    Attributes:
        rel: largest relative fall of the best cost over the window that still counts as
            converged, in [0, 1); 0 waits for a window without any improvement.
        window_s: the window [s], in (0, 3600]; also the least time a solve runs after
            its first exact solution.
        poll_s: the best cost is read at most once per ``poll_s`` [s], in (0, window_s].
    """

    rel: float
    window_s: float
    poll_s: float = POLL_S

    def __post_init__(self) -> None:
        for name in ("rel", "window_s", "poll_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConvergenceError(f"convergence {name} must be a number, got {value!r}")
        # NaN fails every comparison below and infinity every range: both end in the range's message
        if not 0.0 <= self.rel < 1.0:
            raise ConvergenceError(f"convergence REL must be a fraction in [0, 1), got {self.rel!r}")
        if not 0.0 < self.window_s <= MAX_WINDOW_S:
            raise ConvergenceError(f"convergence WINDOW must be a number of seconds in (0, {MAX_WINDOW_S:g}], got {self.window_s!r}")
        if not 0.0 < self.poll_s <= self.window_s:
            raise ConvergenceError(f"convergence poll interval must be in (0, WINDOW], got {self.poll_s!r}")
        object.__setattr__(self, "rel", float(self.rel))
        object.__setattr__(self, "window_s", float(self.window_s))
        object.__setattr__(self, "poll_s", float(self.poll_s))

    @property
    def spec(self) -> str:
        """``REL:WINDOW`` exactly (shortest round-tripping floats): what files store and :func:`parse_convergence` reads."""
        return f"{self.rel!r}:{self.window_s!r}"

    def watch(self) -> ConvergenceWatch:
        """A fresh watch for one solve."""
        return ConvergenceWatch(self)


def parse_convergence(text: str) -> Convergence | None:
    """``off`` -> None (a fixed budget); ``REL:WINDOW`` (e.g. ``0.01:0.2``) -> a :class:`Convergence`.

    Raises:
        ConvergenceError: anything else, in one line that says what is allowed.
    """
    raw = str(text).strip()
    if raw.lower() == OFF:
        return None
    parts = raw.split(":")
    shown = raw if len(raw) <= 40 else raw[:37] + "..."
    if len(parts) != 2:
        raise ConvergenceError(f"--converge takes REL:WINDOW (e.g. 0.01:0.2: stop once the best cost fell by at most 1% "
                               f"in the last 0.2 s) or 'off', got {shown!r}")
    try:
        rel, window = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConvergenceError(f"--converge REL and WINDOW must be numbers (e.g. 0.01:0.2), got {shown!r}") from None
    return Convergence(rel, window)


def convergence_spec(rule: Convergence | None) -> str:
    """The stored spelling of ``rule``: its :attr:`Convergence.spec`, or ``off``."""
    return OFF if rule is None else rule.spec


class ConvergenceWatch:
    """One solve's state of a :class:`Convergence` rule.

    Pass the watch as ``stop`` and its :meth:`configure` as ``configure`` to
    :func:`kgp.contract.ompl.plan_ompl` (its ``converge=`` does both). Afterwards it
    tells how the solve went.

    Attributes:
        rule: the rule.
        first_solution_s: seconds from the first poll to the first read of a finite best
            cost (None: no exact solution was seen); late by at most ``poll_s``.
        stopped_s: seconds from the first poll to the poll that ended the solve because it
            had converged (None: it did not; the budget or another condition ended it).
        reads: how many times the planner's best cost was read.
        best_cost: the last best cost read (inf before a solution).
    """

    def __init__(self, rule: Convergence) -> None:
        self.rule = rule
        self.instance = None
        self.first_solution_s: float | None = None
        self.stopped_s: float | None = None
        self.reads = 0
        self.best_cost = math.inf
        self._started: float | None = None
        self._next_read = 0.0
        self._falls: deque[tuple[float, float]] = deque()  # (seconds, best cost) at each read that saw it fall

    def configure(self, instance) -> None:
        """Hold the planner whose ``bestCost()`` the watch reads; InputError if it has none (not anytime)."""
        if not hasattr(instance, "bestCost"):
            raise ConvergenceError(f"a convergence stop needs an anytime planner (one with a best cost); "
                                   f"{type(instance).__name__} stops at its first solution anyway")
        self.instance = instance

    @property
    def converged(self) -> bool:
        """Whether the rule ended the solve."""
        return self.stopped_s is not None

    def __call__(self) -> bool:
        """OMPL's termination condition: True once the best cost has converged."""
        now = time.perf_counter()
        if now < self._next_read:
            return self.stopped_s is not None
        if self._started is None:
            self._started = now
        self._next_read = now + self.rule.poll_s
        if self.instance is None:
            return False
        self.reads += 1
        return self.observe(now - self._started, self.instance.bestCost().value())

    def observe(self, t: float, cost: float) -> bool:
        """Take the best cost ``cost`` at ``t`` [s into the solve] (non-decreasing ``t``); True once converged.

        This is the rule itself, apart from the clock and the planner, so it can be
        checked on any cost history.
        """
        if self.stopped_s is not None:
            return True
        if not math.isfinite(cost):
            return False
        rule = self.rule
        if self.first_solution_s is None:
            self.first_solution_s = t
        if not self._falls or cost < self._falls[-1][1]:
            self._falls.append((t, cost))
            self.best_cost = cost
        if t - self.first_solution_s < rule.window_s:
            return False
        then = t - rule.window_s
        while len(self._falls) >= 2 and self._falls[1][0] <= then:
            self._falls.popleft()  # the cost at `then` is the last fall at or before it
        before = self._falls[0][1]
        if before - cost <= rule.rel * before:
            self.stopped_s = t
            return True
        return False
