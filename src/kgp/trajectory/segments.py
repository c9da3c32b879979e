"""One segment's timing: the rest-to-rest profile of its path parameter ``s`` (0 -> 1).

A segment ``q0 -> q1`` moves ``q(t) = q0 + s(t) (q1 - q0)``; the joints' limits become
limits on ``s`` (``ds <= min_j v_j / |d_j|``, likewise acceleration and jerk). Three ways
to time it, the first that holds:

* **step**: no jerk limit, and the segment is too short to fill one sample period even at
  full acceleration (a few microradians): a single sample step, the bang-bang seen at its
  ends. Under a jerk limit a step would jump the acceleration, so it is never used there.
* **ruckig**: Ruckig's time-optimal profile, its duration rounded up to whole periods.
* **scaled**: where Ruckig fails (it does on some tiny segments and extreme limit ratios:
  measured on 54 of 3,000 random ones), a closed-form S-curve: jerk ``+J, -J, -J, +J`` for
  a quarter of the duration each, ``s(T) = J T^3 / 32 = 1``, the duration the shortest whole
  number of periods that keeps all three limits (peak speed ``J T^2 / 16``, peak acceleration
  ``J T / 4``). Not time-optimal (up to 41% slower without a jerk limit), but only tiny
  segments take it, where that is a period or two.

A Ruckig profile whose samples break a limit or leave ``[0, 1]`` is replaced by the scaled
one, so the timer's final verification (:func:`kgp.trajectory.timing.time_parameterise`)
never meets a profile it must refuse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ruckig import DurationDiscretization, InputParameter, Result, Ruckig, RuckigError
from ruckig import Trajectory as RuckigTrajectory

from kgp.trajectory.limits import Limits, rest_to_rest_time

#: Slack on a segment's own limit checks (relative): floating-point rounding only. The jerk
#: is a difference of two sampled accelerations, hence the looser bound.
PROFILE_SLACK = 1e-9
JERK_SLACK = 1e-6


@dataclass(frozen=True)
class PathLimits:
    """The limits a segment's joints put on its path parameter ``s`` (unitless, per second powers)."""

    velocity: float
    acceleration: float
    jerk: float  # inf: no jerk limit

    @classmethod
    def of(cls, d: np.ndarray, limits: Limits) -> PathLimits:
        moving = np.abs(d)
        moving = np.where(moving > 0.0, moving, np.nan)  # a joint that does not move imposes nothing
        with np.errstate(over="ignore"):
            jerk = math.inf if limits.jerk is None else float(np.nanmin(np.asarray(limits.jerk) / moving))
            return cls(float(np.nanmin(limits.velocity_array / moving)), float(np.nanmin(limits.acceleration_array / moving)), jerk)


@dataclass(frozen=True, eq=False)
class Segment:
    """A timed segment: ``steps`` sample periods from ``q0`` (a sample, at rest) towards ``q1``.

    Attributes:
        s: (steps, 3) the path parameter, its rate and its second derivative at each of the
            segment's samples ``k / rate``, ``k = 0 .. steps - 1`` (``q1`` is the next segment's first).
        kind: ``step``, ``ruckig`` or ``scaled`` (the module's docstring).
    """

    q0: np.ndarray
    q1: np.ndarray
    s: np.ndarray
    kind: str

    @property
    def steps(self) -> int:
        return len(self.s)

    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities, accelerations (steps, J); the first sample is ``q0`` exactly, at rest."""
        d = self.q1 - self.q0
        positions = self.q0 + self.s[:, :1] * d
        velocities = self.s[:, 1:2] * d
        accelerations = self.s[:, 2:3] * d
        positions[0] = self.q0
        velocities[0] = 0.0
        return positions, velocities, accelerations


def lower_bound_steps(q: np.ndarray, limits: Limits, rate: float) -> float:
    """A lower bound on the sample periods of timing the polyline ``q`` (W, J): each segment takes
    at least its slowest joint's rest-to-rest time without a jerk limit and, under one,
    ``(32 |d| / j)^(1/3)`` (the jerk-only optimum); at least one period. Cheap, vectorised:
    checked against the sample cap before any segment is timed. May be inf."""
    if len(q) < 2:
        return 0.0
    d = np.abs(np.diff(q, axis=0))
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        seconds = rest_to_rest_time(d, limits.velocity_array, limits.acceleration_array)
        if limits.jerk is not None:
            seconds = np.maximum(seconds, np.cbrt(32.0 * d / np.asarray(limits.jerk)))
        steps = np.maximum(np.floor(np.nan_to_num(seconds.max(axis=1), nan=np.inf) * rate), 1.0)
    return float(steps.sum())


class OverBudget(Exception):
    """A segment would take more sample periods than the caller has left (``steps``, at least)."""

    def __init__(self, steps: float) -> None:
        super().__init__(steps)
        self.steps = steps


def time_segment(q0: np.ndarray, q1: np.ndarray, limits: Limits, rate: float, otg: Ruckig, budget: int) -> Segment:
    """Time the segment ``q0 -> q1`` (both (J,), not equal) at ``rate`` [Hz] within ``limits``.

    Raises:
        OverBudget: it would take more than ``budget`` sample periods (nothing is sampled).
    """
    period = 1.0 / rate
    bound = PathLimits.of(q1 - q0, limits)
    if limits.jerk is None and rest_to_rest_time(q1 - q0, limits.velocity_array, limits.acceleration_array).max() <= period:
        return Segment(q0, q1, np.array([[0.0, 0.0, 4.0 / period**2]]), "step")
    s = _ruckig(bound, rate, otg, budget)
    if s is not None and _keeps(s, bound, rate):
        return Segment(q0, q1, s, "ruckig")
    return Segment(q0, q1, scaled(bound, rate, budget), "scaled")


def _ruckig(bound: PathLimits, rate: float, otg: Ruckig, budget: int) -> np.ndarray | None:
    """Ruckig's rest-to-rest profile of ``s`` sampled at ``rate``, or None where Ruckig fails."""
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [1.0]
    inp.current_velocity = inp.current_acceleration = [0.0]
    inp.target_velocity = inp.target_acceleration = [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [bound.velocity], [bound.acceleration], [bound.jerk]
    inp.duration_discretization = DurationDiscretization.Discrete
    profile = RuckigTrajectory(1)
    try:
        result = otg.calculate(inp, profile)
    except (RuckigError, ValueError):  # ValueError: a result code the binding does not know (-101)
        return None
    if result not in (Result.Working, Result.Finished) or not math.isfinite(profile.duration):
        return None
    steps = round(profile.duration * rate)
    if steps > budget:
        raise OverBudget(steps)
    if steps < 1:
        return None
    return np.array([profile.at_time(k / rate) for k in range(steps)], dtype=float).reshape(steps, 3)


def scaled(bound: PathLimits, rate: float, budget: int) -> np.ndarray:
    """The closed-form S-curve of ``s`` (module docstring) sampled at ``rate``, (steps, 3).

    Raises:
        OverBudget: it would take more than ``budget`` sample periods.
    """
    if not min(bound.velocity, bound.acceleration, bound.jerk) > 0.0:  # limits that underflowed to 0
        raise OverBudget(math.inf)
    quarter = max(1.0 / math.sqrt(2.0 * bound.acceleration), 1.0 / (2.0 * bound.velocity),
                  0.0 if math.isinf(bound.jerk) else (1.0 / (2.0 * bound.jerk)) ** (1.0 / 3.0))
    periods = 4.0 * quarter * rate
    if not periods <= budget:  # inf and NaN included
        raise OverBudget(periods)
    steps = max(1, math.ceil(periods - 1e-9))
    tau = steps / (4.0 * rate)
    jerk = 1.0 / (2.0 * tau**3)
    t = np.arange(steps) / rate
    late = t > 2.0 * tau  # the second half mirrors the first: s(t) = 1 - s(T - t)
    s, v, a = _first_half(np.where(late, 4.0 * tau - t, t), tau, jerk)
    return np.column_stack([np.where(late, 1.0 - s, s), v, np.where(late, -a, a)])


def _first_half(t: np.ndarray, tau: float, jerk: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``s, ds, dds`` of the S-curve at times ``t`` in ``[0, 2 tau]`` (jerk ``+J`` to ``tau``, then ``-J``)."""
    u = np.clip(t - tau, 0.0, None)
    rising = t <= tau
    s = np.where(rising, jerk * t**3 / 6.0, jerk * tau**3 / 6.0 + jerk * tau**2 * u / 2.0 + jerk * (tau * u**2 / 2.0 - u**3 / 6.0))
    v = np.where(rising, jerk * t**2 / 2.0, jerk * tau**2 / 2.0 + jerk * (tau * u - u**2 / 2.0))
    a = np.where(rising, jerk * t, jerk * (tau - u))
    return s, v, a


def _keeps(s: np.ndarray, bound: PathLimits, rate: float) -> bool:
    """Whether sampled ``s`` stays in [0, 1] and keeps the path parameter's limits."""
    if not np.all(np.isfinite(s)):
        return False
    on = np.all(s[:, 0] >= -PROFILE_SLACK) and np.all(s[:, 0] <= 1.0 + PROFILE_SLACK)
    fast = np.all(np.abs(s[:, 1]) <= bound.velocity * (1.0 + PROFILE_SLACK))
    pushed = np.all(np.abs(s[:, 2]) <= bound.acceleration * (1.0 + PROFILE_SLACK))
    if math.isinf(bound.jerk) or len(s) < 2:
        return bool(on and fast and pushed)
    # the last sample's acceleration against the rest that follows it (0), as the next segment sees it
    accelerations = np.concatenate([s[:, 2], [0.0]])
    jerky = np.all(np.abs(np.diff(accelerations)) * rate <= bound.jerk * (1.0 + JERK_SLACK))
    return bool(on and fast and pushed and jerky)
