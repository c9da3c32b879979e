"""Time parameterisation: every sample on the path, within the limits, near the time-optimal duration."""

from __future__ import annotations

import numpy as np
import pytest
from planned import planned_paths
from ruckig import InputParameter, Result, Ruckig
from ruckig import Trajectory as RuckigTrajectory

from kgp.errors import TrajectoryError
from kgp.trajectory import Limits, distance_to_polyline, optimal_duration, rest_to_rest_time, time_parameterise

TOLERANCE = 1e-6  # the tolerance on the limits


def random_polylines(rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """Polylines with long, short and tiny segments, and a repeated waypoint."""
    out = []
    for i in range(count):
        n = int(rng.integers(2, 8))
        scale = (2.0, 0.3, 1e-3)[i % 3]
        q = np.clip(np.cumsum(rng.normal(0.0, scale, (n, 6)), axis=0), -np.pi, np.pi)
        if i % 4 == 0:
            q = np.insert(q, 1, q[1], axis=0)
        out.append(q)
    return out


def check_trajectory(trajectory, waypoints: np.ndarray, limits: Limits) -> None:
    """The properties the issue asks of every written trajectory."""
    t, q, dq, ddq = trajectory.times, trajectory.positions, trajectory.velocities, trajectory.accelerations
    assert np.array_equal(q[0], waypoints[0]) and np.array_equal(q[-1], waypoints[-1])
    assert not dq[0].any() and not dq[-1].any()
    assert np.all(np.diff(t) > 0)
    assert np.allclose(t, np.arange(len(t)) / trajectory.rate_hz, rtol=0, atol=1e-12)
    assert np.all(np.abs(dq) <= limits.velocity_array + TOLERANCE)
    assert np.all(np.abs(ddq) <= limits.acceleration_array + TOLERANCE)
    assert distance_to_polyline(q, waypoints).max() <= 1e-9
    # the robot is at rest, exactly at each waypoint, at the sample that says so
    stops = trajectory.waypoint_samples
    assert np.array_equal(q[stops], trajectory.waypoints)
    assert not dq[stops].any()
    # the velocities are those of the positions (central differences), to the
    # change of velocity within one period
    period = 1.0 / trajectory.rate_hz
    central = (q[2:] - q[:-2]) / (2 * period)
    assert np.all(np.abs(central - dq[1:-1]) <= limits.acceleration_array * period + 1e-9)


def test_planned_paths_are_timed_on_the_path_within_the_limits_and_near_optimal():
    limits = Limits.ur5e()
    for path in planned_paths():
        trajectory = time_parameterise(path, limits, 500.0)
        check_trajectory(trajectory, path, limits)
        # never faster than the bound; within 10% of it (the discrete durations cost < 1 period a segment)
        assert 1.0 - 1e-9 <= trajectory.duration_ratio <= 1.10
        assert trajectory.duration_s <= trajectory.optimal_duration_s + (len(path) - 1) / 500.0 + 1e-9


@pytest.mark.parametrize("scales", [(1.0, 1.0), (0.5, 1.0), (1.0, 0.2), (0.1, 0.1)])
def test_random_polylines_at_scaled_limits_and_other_rates(rng, scales):
    limits = Limits.ur5e(*scales)
    for i, path in enumerate(random_polylines(rng, 9)):
        rate = (500.0, 125.0, 1000.0)[i % 3]
        trajectory = time_parameterise(path, limits, rate)
        check_trajectory(trajectory, path, limits)
        assert len(trajectory.waypoints) <= len(path)
        assert trajectory.duration_s <= trajectory.optimal_duration_s + len(trajectory.waypoints) / rate + 1e-9


def test_a_jerk_limit_is_kept_and_costs_little_at_1000_rad_s3():
    limits = Limits.ur5e(jerk=1000.0)
    for path in planned_paths():
        trajectory = time_parameterise(path, limits, 500.0)
        check_trajectory(trajectory, path, limits)
        # jerk between samples within one segment (the waypoint samples start a new profile)
        jerk = np.abs(np.diff(trajectory.accelerations, axis=0)) * 500.0
        assert jerk.max() <= 1000.0 * (1 + 1e-6)
        assert trajectory.duration_ratio <= 1.10


def test_the_analytic_optimum_is_ruckigs_single_joint_optimum(rng):
    """The bound is right: Ruckig's own time-optimal rest-to-rest time of one joint, with no jerk limit."""
    otg = Ruckig(1)
    for distance in np.concatenate([rng.uniform(0, 0.05, 20), rng.uniform(0, 6.3, 40), [np.pi**2 / 5]]):
        v, a = rng.uniform(0.3, 3.2), rng.uniform(1.0, 8.0)
        inp = InputParameter(1)
        inp.current_position, inp.target_position = [0.0], [float(distance)]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [float("inf")]
        out = RuckigTrajectory(1)
        assert otg.calculate(inp, out) in (Result.Working, Result.Finished)
        assert abs(float(rest_to_rest_time(distance, v, a)) - out.duration) <= 1e-9


def test_optimal_duration_takes_the_slowest_joint_of_each_segment():
    limits = Limits.ur5e()
    path = np.zeros((3, 6))
    path[1, 0] = 4.0  # bang-coast-bang: 4/pi + pi/5
    path[2, 0], path[2, 3] = 4.0, -0.5  # bang-bang on joint 4: 2 sqrt(0.5/5)
    assert optimal_duration(path, limits) == pytest.approx(4 / np.pi + np.pi / 5 + 2 * np.sqrt(0.1), abs=1e-12)


def test_a_single_point_is_one_sample_at_rest():
    q = np.full((3, 6), 0.25)
    trajectory = time_parameterise(q, Limits.ur5e())
    assert len(trajectory) == 1 and trajectory.duration_s == 0.0 and trajectory.duration_ratio == 1.0


@pytest.mark.parametrize("bad, needle", [
    (np.zeros((0, 6)), "waypoints"),
    (np.zeros((2, 5)), "waypoints"),
    (np.array([[0.0] * 5 + [np.nan]] * 2), "NaN"),
])
def test_bad_paths_are_refused(bad, needle):
    with pytest.raises(TrajectoryError, match=needle):
        time_parameterise(bad, Limits.ur5e())


@pytest.mark.parametrize("kwargs, needle", [
    ({"velocity_scale": 0.0}, "--velocity-scale"),
    ({"velocity_scale": 1.5}, "--velocity-scale"),
    ({"acceleration_scale": float("nan")}, "--acceleration-scale"),
    ({"jerk": -1.0}, "--jerk"),
])
def test_bad_limits_are_refused(kwargs, needle):
    with pytest.raises(TrajectoryError, match=needle):
        Limits.ur5e(**kwargs)


@pytest.mark.parametrize("rate", [0.0, -5.0, 1e6, float("inf")])
def test_bad_rates_are_refused(rate):
    with pytest.raises(TrajectoryError, match="--rate"):
        time_parameterise(np.zeros((2, 6)) + [[0.0], [0.1]], Limits.ur5e(), rate_hz=rate)


def test_segments_shorter_than_a_period_are_one_step_and_the_ends_stay_exact():
    a = np.linspace(-1.0, 1.0, 6)
    b = a + 0.3
    for path in (np.stack([a, b, b + 1e-16]), np.stack([a, a + 1e-14, b]), np.stack([a, a + 1e-14]),
                 np.stack([a, b, b + 5e-13, b + 1e-12, b + 1e-10, b + 1e-8, b + 3e-6, b - 0.2])):
        trajectory = time_parameterise(path, Limits.ur5e())
        check_trajectory(trajectory, path, Limits.ur5e())
        assert np.array_equal(trajectory.positions[-1], path[-1])


def test_arrival_times_are_those_of_the_timed_samples(rng):
    """Where the timed trajectory is at each sample, arrival_times says when (to the rounding of each
    segment's duration up to a sample period); the times rise along the path."""
    from kgp.trajectory import arrival_times

    rate = 500.0
    for scale in (1.0, 0.4):
        limits = Limits.ur5e(scale, scale)
        for waypoints in random_polylines(rng, 12):
            trajectory = time_parameterise(waypoints, limits, rate)
            w = trajectory.waypoints
            lengths = np.max(np.abs(np.diff(w, axis=0)), axis=1) if len(w) > 1 else np.zeros(0)
            # each sample's arc length: its segment's start plus how far along it the sample is
            segment = np.clip(np.searchsorted(trajectory.waypoint_samples, np.arange(len(trajectory)), side="right") - 1,
                              0, max(len(w) - 2, 0))
            along = np.concatenate([[0.0], np.cumsum(lengths)])[segment] + np.max(np.abs(trajectory.positions - w[segment]), axis=1)
            arrival = arrival_times(w, along, limits)
            assert np.all(np.diff(arrival) >= -1e-12)
            # never later than the samples, and at most one period late per segment begun
            assert np.all(arrival <= trajectory.times + 1e-9)
            assert np.all(trajectory.times - arrival <= (segment + 1) / rate + 1e-9)
    assert arrival_times(np.zeros((1, 6)), np.array([0.0, 1.0]), Limits.ur5e()).tolist() == [0.0, 0.0]
