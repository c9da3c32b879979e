"""Ways out for a robot the arm will reach where it stops (:meth:`kgp.simulate.timed._TimedRun._avoid`).

Two kinds, both starting with the braking to rest ``stop`` (a :class:`~kgp.simulate.motion.Motion`):

* :func:`planned_way_out`: a short motion to a configuration away from where the arm is heading,
  clear of the boxes, checked against the prediction at its own times and while waiting at its end;
  within the re-plan budget (one :class:`~kgp.simulate.result.Replan` of scope ``way-out``);
* :func:`joint_moves`: the fixed fallback, ``retreat_rad`` along one joint either way.
"""

from __future__ import annotations

import math
import time

import numpy as np

#: Configurations drawn around the robot for a planned way out, and how many of the best are tried
#: (straight moves, then the planner's paths).
CANDIDATES, TRIED = 64, 3


def joint_moves(run, stop) -> list:
    """After braking, ``retreat_rad`` along each joint, either way (12 straight moves), those clear of the
    boxes all along (the arm is checked by the caller, in time)."""
    q = stop.positions[-1]
    static = run.truth.checker.with_human(None)
    targets = q + run.config.retreat_rad * np.vstack([np.eye(6), -np.eye(6)])
    clear = static.is_motion_valid_batch(np.repeat(q[None], len(targets), axis=0), targets)
    return [stop.then(run._timed(np.stack([q, target]))) for target in targets[clear]]


def candidates(run, q: np.ndarray) -> np.ndarray:
    """Seeded configurations within ``2 retreat_rad`` of ``q`` per joint, clear of the boxes; (N, 6)."""
    static = run.truth.checker.with_human(None)
    robot = static.robot
    rng = np.random.default_rng(np.random.SeedSequence([run.seed, len(run.replans), 26]))
    reach = 2 * run.config.retreat_rad
    drawn = np.clip(q + rng.uniform(-reach, reach, (CANDIDATES, len(q))), robot.lower, robot.upper)
    return drawn[static.is_valid_batch(drawn)]


def straight_positions(q: np.ndarray, targets: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                       after: np.ndarray) -> np.ndarray:
    """Where straight rest-to-rest moves from ``q`` (6,) to each of ``targets`` (N, 6) are ``after`` (M,) [s]
    from their start, (N, M, 6): bang-coast-bang on the path parameter, its speed and acceleration the
    largest the joint limits ``velocity``, ``acceleration`` (6,) allow along the move (the timed trajectory's
    profile on one segment, without its jerk-free corners: for ranking only)."""
    d = targets - q
    span = np.maximum(np.abs(d), 1e-12)
    top = np.min(velocity / span, axis=1)[:, None]  # path parameter per second
    rate = np.min(acceleration / span, axis=1)[:, None]
    ramp = np.minimum(top / rate, np.sqrt(1.0 / rate))  # time to the top speed, or to half-way
    peak = rate * ramp
    total = 2 * ramp + np.maximum(0.0, 1.0 - peak * ramp) / peak
    tau = np.minimum(after[None, :], total)
    rising = 0.5 * rate * tau**2
    coasting = 0.5 * peak * ramp + peak * (tau - ramp)
    falling = 1.0 - 0.5 * rate * (total - tau) ** 2
    s = np.where(tau < ramp, rising, np.where(tau < total - ramp, coasting, falling))
    return q + s[:, :, None] * d[:, None, :]


def _margins(run, q: np.ndarray, targets: np.ndarray, t_rest: float) -> np.ndarray:
    """For the straight move from ``q`` to each target starting at rest at ``t_rest``, then waiting there, its
    smallest distance [m] from where the arm is predicted at each sample's time over the look-ahead; (N,)."""
    limits = run.timed.limits
    scale = run.scene.speed_scale(run.motion.positions[run.k], limits, run.config.dt)
    after = np.arange(1, max(2, int(math.ceil(run.config.lookahead_s * 50))) + 1) / 50.0  # 50 Hz: ranking only
    states = straight_positions(q, targets, limits.velocity_array * min(1.0, scale), limits.acceleration_array, after)
    times = np.tile(t_rest + after, len(targets))
    apart = run.separation.to_poses(states.reshape(-1, len(q)), run.scene.motion.at(times)).min(axis=1)
    return apart.reshape(len(targets), len(after)).min(axis=1)


def planned_way_out(run, stop, t: float):
    """A way out planned after braking (``stop``, from tick time ``t``) to a configuration away from the
    arm, clear over the look-ahead and waiting there; the motion, or None. Recorded as a re-plan.

    The straight moves to the drawn configurations (those clear of the boxes) are ranked by their smallest
    distance from the predicted arm over the look-ahead, each sample at its own time; the best is taken if
    the checker finds it clear (:meth:`kgp.simulate.timed.TimedScene.first_contact`), else the planner plans
    to the best few targets (the arm where it is predicted when the robot is at rest), within the budget.
    """
    from kgp.simulate.result import Replan
    from kgp.simulate.scene import VALIDATION_SHARE

    config, timed = run.config, run.timed
    began = time.perf_counter()
    deadline = began + (1 - VALIDATION_SHARE) * config.replan_time_s
    q = stop.positions[-1]
    t_rest = t + (len(stop) - 1) / timed.rate
    static = run.truth.checker.with_human(None)
    targets = candidates(run, q)
    chosen = None
    if len(targets) and run.separation is not None:
        straight = static.is_motion_valid_batch(np.repeat(q[None], len(targets), axis=0), targets)
        margins = _margins(run, q, targets, t_rest)
        for i in np.argsort(-np.where(straight, margins, -np.inf), kind="stable")[:TRIED]:
            if not straight[i] or margins[i] <= 0 or time.perf_counter() >= deadline:
                break
            motion = stop.then(run._timed(np.stack([q, targets[i]])))
            if timed.first_contact(motion, 0, t, hold_at=len(motion) - 1) == math.inf:
                chosen = motion
                break
        for i in np.argsort(-margins, kind="stable")[:TRIED]:
            left = deadline - time.perf_counter()
            if chosen is not None or straight[i] or left <= 0:
                continue
            planned = run.planner.plan(run.scene.at(t_rest), q, targets[i], time_limit=left,
                                       seed=run.seed + len(run.replans) + 1)
            if planned.success:
                motion = stop.then(run._timed(np.asarray(planned.waypoints, dtype=float)))
                if timed.first_contact(motion, 0, t, hold_at=len(motion) - 1) == math.inf:
                    chosen = motion
    run.replans.append(Replan(time_s=t, latency_s=time.perf_counter() - began, success=chosen is not None,
                              scope="way-out"))
    return chosen
