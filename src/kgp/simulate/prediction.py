"""What the robot knows of the worker's arm: the simulator's own motion, or a bound from sensing.

The timed loop (:mod:`kgp.simulate.timed`) asks a prediction two things, both through the interface of
:class:`kgp.simulate.scene.ArmScene` (``at``, ``motion.at``, ``first_blocked``, ``first_reached``):

* **where the arm is heading** (``first_blocked``, ``at``, ``motion.at``): which path is blocked, when to
  re-plan, hold or leave, what the planner plans around;
* **where the arm can be** (``first_reached``): the braking rule moves the robot only while, for every
  time up to its stopping time, it stays outside that set.

``known`` is the :class:`~kgp.simulate.scene.ArmScene` itself: both answers are the true motion.
``bounded`` (:class:`BoundedPrediction`) knows only the pose its sensor gave at the tick, taken
``sensing_latency_s`` before it, each joint within ``sensing_noise_m``. Where the arm can be at a time
``tau`` is the sensed arm's capsules, each grown by ``v_h (tau - t_s) + e_h`` (``t_s`` the sensing time,
``v_h`` the capsule's speed bound, ``e_h`` what the noise can move its axis); the derivation is in
docs/simulate.md ("The bounded prediction"). Where it is heading is the sensed pose moved on at the
velocity sensed over :data:`VELOCITY_WINDOW_S` (noisy; it only steers, the bound keeps the robot safe).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from kgp.simulate.separation import Separation, arm_axes, first_invalid, valid_among

#: Baseline [s] of the sensed velocity: the difference of two sensed poses this far apart.
VELOCITY_WINDOW_S = 0.1
#: Longest extrapolation [s] of the sensed velocity; after it the heading holds still.
HEADING_HORIZON_S = 1.0
#: Slowest a motion timed near the arm is made, as a fraction of the velocity limit.
SLOWEST_SCALE = 0.125


def make_prediction(scene, config, seed: int):
    """The prediction ``config.prediction`` names, over ``scene`` (:class:`~kgp.simulate.scene.ArmScene`, the truth)."""
    if config.prediction == "known":
        return scene
    return BoundedPrediction(scene, config, seed)


class _Heading:
    """The arm's heading as a motion: the sensed pose moved on at the sensed velocity."""

    def __init__(self) -> None:
        self.pose, self.velocity, self.time = None, np.zeros((4, 3)), 0.0

    def at(self, t):
        t_arr = np.asarray(t, dtype=float)
        ahead = np.clip(np.atleast_1d(t_arr).ravel() - self.time, 0.0, HEADING_HORIZON_S)
        out = self.pose[None] + ahead[:, None, None] * self.velocity[None]
        return out[0] if t_arr.ndim == 0 else out.reshape(t_arr.shape + (4, 3))


class BoundedPrediction:
    """The arm as a sensor gives it, and the set it can reach from there at bounded speeds.

    Args:
        scene: the truth (:class:`~kgp.simulate.scene.ArmScene`): what the sensor measures.
        config: :class:`~kgp.simulate.config.SimulationConfig` (speeds, noise, latency, rate).
        seed: seeds the sensing noise.

    :meth:`observe` takes the tick's sensing; every answer until the next one uses it.
    """

    def __init__(self, scene, config, seed: int) -> None:
        self.truth, self.config = scene, config
        self.checker = scene.checker
        self.static = scene.checker.with_human(None)
        self.separation = Separation(scene.checker)
        self.motion = _Heading()
        self.speeds = np.array([config.body_speed_m_s, config.body_speed_m_s, config.hand_speed_m_s])
        self.rng = np.random.default_rng(np.random.SeedSequence([int(seed), 26]))
        back = max(1, round(VELOCITY_WINDOW_S / config.dt))
        self.history: deque = deque(maxlen=back + 1)  # (sensing time, sensed pose)
        self.sensed_at, self.axes, self.margins = 0.0, None, np.zeros(3)

    def _sense(self, t_s: float) -> np.ndarray:
        """The sensor's pose for time ``t_s``: each joint moved by up to ``sensing_noise_m`` in a random direction."""
        pose = np.array(self.truth.motion.at(t_s), dtype=float)
        noise = self.config.sensing_noise_m
        if noise > 0:
            direction = self.rng.normal(size=(4, 3))
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            pose += direction * noise * self.rng.uniform(0.0, 1.0, size=(4, 1)) ** (1 / 3)
        return pose

    def observe(self, t: float) -> None:
        """The sensing of the tick at ``t`` [s]: the pose of ``t - sensing_latency_s``."""
        t_s = t - self.config.sensing_latency_s
        pose = self._sense(t_s)
        self.history.append((t_s, pose))
        first_t, first = self.history[0]
        velocity = (pose - first) / (t_s - first_t) if t_s > first_t else np.zeros((4, 3))
        self.motion.pose, self.motion.velocity, self.motion.time = pose, velocity, t_s
        self.sensed_at = t_s
        self.axes = arm_axes(self.separation.lengths, pose)[0]
        self.margins = self._noise_margins(pose)

    def _noise_margins(self, pose: np.ndarray) -> np.ndarray:
        """How far [m] each capsule's axis of the true arm can lie from the sensed one's, the joints each
        within ``e`` = ``sensing_noise_m``: the centre moves by <= e, the direction by <= 4e / D (D the
        sensed segment's length less 2e), so an end at l / 2 from it by <= e (1 + 2 l / D)."""
        e = self.config.sensing_noise_m
        if e == 0:
            return np.zeros(3)
        spans = np.linalg.norm(np.diff(pose, axis=0), axis=1) - 2 * e
        return e * (1 + 2 * self.separation.lengths / np.maximum(spans, 1e-3))

    # -- where the arm is heading (the ArmScene interface) ----------------------------------
    def at(self, t: float):
        """The checker with the arm where it is heading at ``t`` [s]."""
        return self.checker.with_human(self.motion.at(t))

    def valid_each(self, states: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Whether each of ``states`` (M, 6) is clear of the heading at its time (``times`` (M,)); (M,) bool."""
        return valid_among(self.checker, self.separation, states, self.motion.at(np.asarray(times, dtype=float)))

    def first_blocked(self, states: np.ndarray, times: np.ndarray) -> int | None:
        """Index of the first of ``states`` (M, 6) in collision with the heading at ``times`` (M,); None if none."""
        if len(states) == 0:
            return None
        return first_invalid(self.valid_each(states, times))

    # -- where the arm can be -----------------------------------------------------------------
    def growth(self, times: np.ndarray) -> np.ndarray:
        """How far [m] each capsule of the sensed arm may have grown by ``times`` (M,); (M, 3)."""
        since = np.maximum(np.asarray(times, dtype=float) - self.sensed_at, 0.0)
        return since[:, None] * self.speeds[None] + self.margins[None]

    def first_reached(self, states: np.ndarray, times: np.ndarray) -> int | None:
        """Index of the first of ``states`` (M, 6) that is in a box or that the arm can reach by its time (M,)."""
        if len(states) == 0:
            return None
        reached = np.any(self.separation.to_axes(states, self.axes) <= self.growth(times), axis=1)
        reached |= ~self.static.is_valid_batch(states)
        hits = np.flatnonzero(reached)
        return int(hits[0]) if len(hits) else None

    def restart_slack(self, states: np.ndarray, times: np.ndarray) -> np.ndarray:
        """How far [m] each of ``states`` (M, 6) is beyond the restart distance of the heading at its time
        (M,): the least over the arm's capsules of the distance less ``v_h (L + 3 dt) + e_h``, the reach of
        the capsule over a step from rest, its stop and a tick at rest; (M,). Where it is <= 0 a robot at rest
        there with the arm there cannot move (:mod:`kgp.simulate.escape`)."""
        reach = self.speeds * (self.config.sensing_latency_s + 3 * self.config.dt) + self.margins
        apart = self.separation.to_poses(states, self.motion.at(np.asarray(times, dtype=float)))
        return (apart - reach[None]).min(axis=1)

    def speed_scale(self, q: np.ndarray, limits, dt: float) -> float:
        """Fraction of the velocity limit for a motion timed from rest at ``q`` (6,), within
        [:data:`SLOWEST_SCALE`, 1]: speed and separation monitoring's speed reduction, so that near the arm
        the braking rule stops the robot less often. A stop from a fraction ``s`` of full speed takes
        ``s T`` (``T`` the stop from full speed); the rule needs the arm's reach over that, two ticks and
        the latency to stay within the separation ``d`` from the reachable set now:
        ``s = (d / v - 2 dt - latency) / T``, ``v`` the fastest capsule's speed."""
        gap = float(np.min(self.separation.to_axes(np.asarray(q, dtype=float)[None], self.axes) - self.margins))
        stop = float(np.max(limits.velocity_array / limits.acceleration_array))
        fastest = float(np.max(self.speeds))
        if fastest <= 0 or stop <= 0:
            return 1.0
        allowed = gap / fastest - 2 * dt - self.config.sensing_latency_s
        return float(np.clip(allowed / stop, SLOWEST_SCALE, 1.0))
