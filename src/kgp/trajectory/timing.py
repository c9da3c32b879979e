"""Time parameterisation of a joint-space path with Ruckig: stop at every waypoint.

Why stop at each waypoint. A kgp path is a polyline whose segments were each
collision-checked. Stopping at every waypoint lets each segment be a straight
rest-to-rest motion ``q(t) = q_i + s(t) (q_{i+1} - q_i)``, ``s`` rising from 0 to 1, so
every state of the motion lies on a checked segment. Blending the corners would be
faster but leaves the checked path, so it is not done here.

How. Ruckig (Berscheid & Kroeger, RSS 2021) times the path parameter ``s`` of each
segment, one degree of freedom, time-optimally within the limits the joints impose on
it: ``ds <= min_j v_j / |d_j|``, ``dds <= min_j a_j / |d_j|`` (and jerk likewise), ``d``
the segment. That is Ruckig's phase synchronisation done by hand: a 6-DOF Ruckig call
with phase synchronisation and discrete durations fell back to time synchronisation on
some short segments (measured 6e-5 rad off the segment for 1-2 mrad segments), while
timing ``s`` keeps the motion on the segment by construction (~1e-16 rad).

Why discrete durations. Each segment's duration is rounded up to a whole number of
sample periods (Ruckig's ``DurationDiscretization.Discrete``), so samples are evenly
spaced over the whole motion and every waypoint is itself a sample, at rest. The cost
is under one period per segment. A segment too short to fill one period even at full
acceleration (a few microradians; Ruckig fails on them) is a single sample step, unless
a jerk limit forbids the step; where Ruckig fails, a closed-form S-curve times the
segment (:mod:`kgp.trajectory.segments`).

How long. At most :data:`MAX_SAMPLES` samples: a cheap lower bound on the count is
checked before any segment is timed, each segment's exact count before it is sampled.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from ruckig import Ruckig

from kgp.errors import KgpError, TrajectoryError
from kgp.trajectory.limits import Limits, optimal_duration
from kgp.trajectory.segments import JERK_SLACK, OverBudget, lower_bound_steps, time_segment

#: Largest sample rate accepted [Hz]; 10 kHz is 20x the e-Series control rate.
MAX_RATE_HZ = 10_000.0
#: How far a sample may lie from its segment [rad] before the result is refused.
ON_PATH_TOLERANCE = 1e-9
#: Slack on the limit checks, relative to the limit: floating-point rounding only.
LIMIT_SLACK = 1e-9
#: Most samples of one trajectory: 100 s at the UR e-Series' 500 Hz (planned paths take 2-20 s),
#: 5 s at the highest rate. Bounds the memory and the time of every write (measured at 48,500
#: samples: the JSON export 20 MB on disk, 165 MB peak, under 4 s); checked before a sample is computed.
MAX_SAMPLES = 50_000


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A timed joint trajectory sampled at a fixed rate.

    Attributes:
        times: sample times [s], (N,); ``times[k] = k / rate_hz``.
        positions: (N, J) [rad], J joints; the first and last rows are the path's ends exactly.
        velocities: (N, J) [rad/s]; zero at every waypoint.
        accelerations: (N, J) [rad/s^2].
        waypoints: the path that was timed, (W, J) [rad], zero-length segments dropped.
        waypoint_samples: index of the sample at each waypoint, (W,); the robot is at
            rest there.
        limits: the limits every sample keeps.
        rate_hz: samples per second.
        optimal_duration_s: the time-optimal stop-at-each-waypoint duration of the same
            waypoints with no jerk limit [s] (the lower bound; see ``duration_ratio``).
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    waypoints: np.ndarray
    waypoint_samples: np.ndarray
    limits: Limits
    rate_hz: float
    optimal_duration_s: float

    @property
    def duration_s(self) -> float:
        return float(self.times[-1])

    @property
    def duration_ratio(self) -> float:
        """Duration over the time-optimal one (1.0 for a single point)."""
        return self.duration_s / self.optimal_duration_s if self.optimal_duration_s > 0 else 1.0

    def __len__(self) -> int:
        return len(self.times)


def _check_rate(rate_hz: float) -> float:
    rate = float(rate_hz)
    if not (np.isfinite(rate) and 1.0 <= rate <= MAX_RATE_HZ):
        raise TrajectoryError(f"--rate must be in [1, {MAX_RATE_HZ:g}] Hz, got {rate:g}")
    return rate


def _check_waypoints(waypoints, joints: int) -> np.ndarray:
    q = np.asarray(waypoints, dtype=float)
    if q.ndim != 2 or q.shape[1] != joints or len(q) == 0:
        raise TrajectoryError(f"a path to time needs (W >= 1, {joints}) waypoints [rad], one column per joint of the limits, "
                              f"got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise TrajectoryError("the path has a NaN or infinite waypoint")
    # A repeated waypoint is a zero-length segment: nothing to time.
    keep = np.ones(len(q), dtype=bool)
    keep[1:] = np.any(np.diff(q, axis=0) != 0.0, axis=1)
    return q[keep]


def distance_to_polyline(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """Joint-space distance [rad] of each point (N, J) to the nearest segment of the
    polyline ``waypoints`` (W, J); shape (N,)."""
    points = np.asarray(points, dtype=float)
    w = np.asarray(waypoints, dtype=float)
    if len(w) == 1:
        return np.linalg.norm(points - w[0], axis=1)
    best = np.full(len(points), np.inf)
    for a, b in zip(w[:-1], w[1:]):
        d = b - a
        length2 = float(d @ d)
        s = np.clip((points - a) @ d / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(points))
        best = np.minimum(best, np.linalg.norm(points - (a + s[:, None] * d), axis=1))
    return best


def time_parameterise(waypoints, limits: Limits, rate_hz: float = 500.0) -> Trajectory:
    """Time a path so that it stops at each waypoint, within ``limits``, sampled at ``rate_hz``.

    Args:
        waypoints: the path [rad], (W, J), straight joint-space segments between rows; J the
            joints of ``limits``.
        limits: joint limits (the path's robot's: :meth:`Limits.of`).
        rate_hz: sample rate [Hz], 1 to 10,000 (500: the UR e-Series control rate).

    Returns:
        The sampled :class:`Trajectory`. Every sample lies within 1e-9 rad of the path
        and within the limits; a Ruckig result that does not is refused (KgpError).

    Shapes:
        N = 1 + sum of the segments' sample counts.
    """
    rate = _check_rate(rate_hz)
    q = check_length(waypoints, limits, rate)
    otg = Ruckig(1, 1.0 / rate)
    timing = _binding(limits, rate)
    segments, total = [], 1
    for q0, q1 in zip(q[:-1], q[1:]):
        try:
            segments.append(time_segment(q0, q1, timing, rate, otg, MAX_SAMPLES - total))
        except OverBudget as exc:
            raise TrajectoryError(_too_many(total + exc.steps, rate, "at least ")) from None
        total += segments[-1].steps
    joints = q.shape[1]
    parts = [segment.samples() for segment in segments] + [(q[-1:], np.zeros((1, joints)), np.zeros((1, joints)))]
    positions = np.concatenate([p for p, _, _ in parts])
    trajectory = Trajectory(
        times=np.arange(len(positions)) / rate,
        positions=positions,
        velocities=np.concatenate([v for _, v, _ in parts]),
        accelerations=np.concatenate([a for _, _, a in parts]),
        waypoints=q,
        waypoint_samples=np.concatenate([[0], np.cumsum([segment.steps for segment in segments], dtype=int)]).astype(int),
        limits=limits,
        rate_hz=rate,
        optimal_duration_s=optimal_duration(q, limits),
    )
    _verify(trajectory)
    return trajectory


def check_length(waypoints, limits: Limits, rate_hz: float) -> np.ndarray:
    """The checks :func:`time_parameterise` makes before it times anything, cheap, for a caller
    to make first: the rate, the waypoints' shape and numbers, and a lower bound on the samples
    against :data:`MAX_SAMPLES` (TrajectoryError). Returns the waypoints, repeats dropped."""
    rate = _check_rate(rate_hz)
    q = _check_waypoints(waypoints, len(limits.velocity))
    bound = lower_bound_steps(q, limits, rate) + 1
    if not bound <= MAX_SAMPLES:
        raise TrajectoryError(_too_many(bound, rate, "at least "))
    return q


def _binding(limits: Limits, rate: float) -> Limits:
    """``limits``, less a jerk limit the samples cannot tell from none: one that allows the
    acceleration to swing from -a to +a within one period (Ruckig fails on such extreme ratios)."""
    if limits.jerk is not None and np.all(np.asarray(limits.jerk) >= 2.0 * limits.acceleration_array * rate):
        return replace(limits, jerk=None)
    return limits


def _too_many(samples: float, rate: float, prefix: str = "") -> str:
    return (f"the trajectory would take {prefix}{_count(samples)} samples ({_count(samples / rate)} s at {rate:g} Hz); "
            f"at most {MAX_SAMPLES:,} are allowed: lower --rate, raise --velocity-scale, --acceleration-scale "
            f"or --jerk, or time a shorter path")


def _count(value: float) -> str:
    return f"{value:,.0f}" if value < 1e15 else f"{value:.3g}"


def _verify(trajectory: Trajectory) -> None:
    """Refuse a result that breaks what :func:`time_parameterise` promises."""
    limits = trajectory.limits
    off = float(distance_to_polyline(trajectory.positions, trajectory.waypoints).max())
    if off > ON_PATH_TOLERANCE:
        raise KgpError(f"the timed trajectory leaves the path by {off:.3g} rad (allowed {ON_PATH_TOLERANCE:g})")
    for name, values, bound in (("velocity", trajectory.velocities, limits.velocity_array),
                                ("acceleration", trajectory.accelerations, limits.acceleration_array)):
        excess = float((np.abs(values) - bound * (1.0 + LIMIT_SLACK)).max())
        if excess > 0.0:
            raise KgpError(f"the timed trajectory exceeds the {name} limit by {excess:.3g}")
    if limits.jerk is not None and len(trajectory) > 1:
        # the jerk between consecutive samples, across the waypoints too (each starts a new profile)
        jerk = np.abs(np.diff(trajectory.accelerations, axis=0)) * trajectory.rate_hz
        excess = float((jerk - np.asarray(limits.jerk) * (1.0 + JERK_SLACK)).max())
        if excess > 0.0:
            raise KgpError(f"the timed trajectory exceeds the jerk limit by {excess:.3g} rad/s^3")
