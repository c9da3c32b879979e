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
acceleration (a few microradians; Ruckig fails on them) is a single sample step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ruckig import DurationDiscretization, InputParameter, Result, Ruckig, RuckigError
from ruckig import Trajectory as RuckigTrajectory

from kgp.errors import KgpError, TrajectoryError
from kgp.trajectory.limits import Limits, optimal_duration, rest_to_rest_time

#: Largest sample rate accepted [Hz]; 10 kHz is 20x the e-Series control rate.
MAX_RATE_HZ = 10_000.0
#: How far a sample may lie from its segment [rad] before the result is refused.
ON_PATH_TOLERANCE = 1e-9
#: Slack on the limit checks, relative to the limit: floating-point rounding only.
LIMIT_SLACK = 1e-9


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A timed joint trajectory sampled at a fixed rate.

    Attributes:
        times: sample times [s], (N,); ``times[k] = k / rate_hz``.
        positions: (N, 6) [rad]; the first and last rows are the path's ends exactly.
        velocities: (N, 6) [rad/s]; zero at every waypoint.
        accelerations: (N, 6) [rad/s^2].
        waypoints: the path that was timed, (W, 6) [rad], zero-length segments dropped.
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


def _check_waypoints(waypoints) -> np.ndarray:
    q = np.asarray(waypoints, dtype=float)
    if q.ndim != 2 or q.shape[1] != 6 or len(q) == 0:
        raise TrajectoryError(f"a path to time needs (W >= 1, 6) waypoints [rad], got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise TrajectoryError("the path has a NaN or infinite waypoint")
    # A repeated waypoint is a zero-length segment: nothing to time.
    keep = np.ones(len(q), dtype=bool)
    keep[1:] = np.any(np.diff(q, axis=0) != 0.0, axis=1)
    return q[keep]


def _segment_input(q0: np.ndarray, q1: np.ndarray, limits: Limits) -> InputParameter:
    """Ruckig's input for the path parameter ``s`` of the segment ``q0 -> q1``, 0 to 1, rest to rest."""
    moving = np.abs(q1 - q0)
    moving = np.where(moving > 0.0, moving, np.nan)  # a joint that does not move imposes nothing
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [1.0]
    inp.current_velocity = inp.current_acceleration = [0.0]
    inp.target_velocity = inp.target_acceleration = [0.0]
    inp.max_velocity = [float(np.nanmin(limits.velocity_array / moving))]
    inp.max_acceleration = [float(np.nanmin(limits.acceleration_array / moving))]
    inp.max_jerk = [float("inf") if limits.jerk is None else float(np.nanmin(np.asarray(limits.jerk) / moving))]
    inp.duration_discretization = DurationDiscretization.Discrete
    return inp


def distance_to_polyline(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """Joint-space distance [rad] of each point (N, 6) to the nearest segment of the
    polyline ``waypoints`` (W, 6); shape (N,)."""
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


def time_parameterise(waypoints, limits: Limits | None = None, rate_hz: float = 500.0) -> Trajectory:
    """Time a path so that it stops at each waypoint, within ``limits``, sampled at ``rate_hz``.

    Args:
        waypoints: the path [rad], (W, 6), straight joint-space segments between rows.
        limits: joint limits (default: the UR5e's, unscaled, no jerk limit).
        rate_hz: sample rate [Hz], 1 to 10,000 (500: the UR e-Series control rate).

    Returns:
        The sampled :class:`Trajectory`. Every sample lies within 1e-9 rad of the path
        and within the limits; a Ruckig result that does not is refused (KgpError).

    Shapes:
        N = 1 + sum of the segments' sample counts.
    """
    limits = limits or Limits.ur5e()
    rate = _check_rate(rate_hz)
    q = _check_waypoints(waypoints)
    period = 1.0 / rate
    otg = Ruckig(1, period)
    positions, velocities, accelerations = [], [], []
    waypoint_samples = [0]
    profile = RuckigTrajectory(1)
    for q0, q1 in zip(q[:-1], q[1:]):
        if rest_to_rest_time(q1 - q0, limits.velocity_array, limits.acceleration_array).max() <= period:
            # shorter than one period even at full acceleration (a few microradians): one
            # sample step, the bang-bang seen at its ends. Ruckig fails on such segments.
            positions.append(q0[None].copy())
            velocities.append(np.zeros((1, 6)))
            accelerations.append((4.0 * (q1 - q0) / period**2)[None])
            waypoint_samples.append(waypoint_samples[-1] + 1)
            continue
        try:
            result = otg.calculate(_segment_input(q0, q1, limits), profile)
        except RuckigError as exc:
            raise KgpError(f"Ruckig could not time the segment {q0.tolist()} -> {q1.tolist()}: {exc}") from None
        if result not in (Result.Working, Result.Finished):
            raise KgpError(f"Ruckig could not time the segment {q0.tolist()} -> {q1.tolist()}: {result}")
        steps = int(round(profile.duration * rate))
        s = np.array([profile.at_time(k / rate) for k in range(steps)]).reshape(steps, 3)
        d = q1 - q0
        positions.append(q0 + s[:, :1] * d)
        velocities.append(s[:, 1:2] * d)
        accelerations.append(s[:, 2:3] * d)
        # The segment's first sample is its waypoint, exactly and at rest.
        positions[-1][0] = q0
        velocities[-1][0] = 0.0
        waypoint_samples.append(waypoint_samples[-1] + steps)
    positions.append(q[-1:])
    velocities.append(np.zeros((1, 6)))
    accelerations.append(np.zeros((1, 6)))
    positions = np.concatenate(positions)
    trajectory = Trajectory(
        times=np.arange(len(positions)) / rate,
        positions=positions,
        velocities=np.concatenate(velocities),
        accelerations=np.concatenate(accelerations),
        waypoints=q,
        waypoint_samples=np.asarray(waypoint_samples, dtype=int),
        limits=limits,
        rate_hz=rate,
        optimal_duration_s=optimal_duration(q, limits),
    )
    _verify(trajectory)
    return trajectory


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
