"""The control loop's settings (:class:`SimulationConfig`), validated where they enter."""

from __future__ import annotations

from dataclasses import dataclass

from kgp.errors import InputError

#: Defaults of the look-ahead [s] and the re-plan budget [s] for timed execution (``--timed``),
#: where the look-ahead must cover the braking distance and a failing re-plan runs to its budget
#: while the robot holds: on the shipped dynamic cell (50 episodes, kg-hybrid, loaded machine)
#: 1.0 s / 0.02 s reached the goal in 96-98% of episodes with 11-16 ms median and 20-21 ms p95
#: re-plan latency, against 92-94% and 32 ms at the constant-speed defaults 0.5 s / 0.04 s
#: (docs/simulate.md).
TIMED_LOOKAHEAD_S = 1.0
TIMED_REPLAN_TIME_S = 0.02

#: What the robot may know of the worker's arm (:mod:`kgp.simulate.prediction`).
PREDICTIONS = ("known", "bounded")


def execution_defaults(timed: bool, lookahead_s: float | None, replan_time_s: float | None) -> tuple[float, float]:
    """(look-ahead, re-plan budget) [s]: the given values, else the defaults of the execution mode."""
    if lookahead_s is None:
        lookahead_s = TIMED_LOOKAHEAD_S if timed else SimulationConfig.lookahead_s
    if replan_time_s is None:
        replan_time_s = TIMED_REPLAN_TIME_S if timed else SimulationConfig.replan_time_s
    return lookahead_s, replan_time_s


@dataclass(frozen=True)
class SimulationConfig:
    """The control loop's settings.

    Attributes:
        rate_hz: control rate [Hz]: one tick every ``1 / rate_hz`` s.
        speed_rad_s: largest speed of any joint [rad/s].
        lookahead_s: how far ahead [s] the path is checked against the arm's motion.
        episode_time_s: simulated time [s] after ``t0`` by which the goal must be reached (the episode's
            limit; ``time_limit_s`` in files written before the rename: :meth:`from_dict` reads both).
        plan_time_s: wall-clock budget [s] of the initial plan.
        replan_time_s: wall-clock budget [s] of each re-plan (all its planner calls).
        replan: re-plan when a collision is coming; False follows the first plan blindly.
        rejoin: re-plan locally first: from the robot to the first point of its path
            past the blocked stretch (``rejoin_clear_rad`` of clear path after it),
            keeping the rest, with ``rejoin_share`` of the budget; the full re-plan to
            the goal gets what is left when that fails. False: always the full re-plan.
        rejoin_clear_rad: how much clear path [rad] must follow the blocked stretch
            where the local re-plan rejoins it.
        rejoin_share: the local re-plan's share of ``replan_time_s``.
        timed: follow the timed trajectory of each path (:mod:`kgp.simulate.timed`):
            accelerations within the limits, a stop at every waypoint, braking before a
            re-plan; ``speed_rad_s`` is then unused.
        velocity_scale, acceleration_scale: with ``timed``, fractions in (0, 1] of the
            UR5e's joint limits (pi rad/s, 5 rad/s^2).
        retreat_rad: with ``timed``, when the arm comes at the robot and neither going on,
            a re-plan nor stopping is clear, go back this far [rad] along the executed
            path (0: never).
        prediction: with ``timed``, what the robot knows of the arm (:mod:`kgp.simulate.prediction`):
            ``known`` (the simulator's own motion, the future included) or ``bounded`` (the sensed
            pose only; the arm can be anywhere its parts reach at ``body_speed_m_s`` /
            ``hand_speed_m_s`` from it).
        body_speed_m_s, hand_speed_m_s: with ``bounded``, the largest speeds [m/s] of the upper arm
            and forearm, and of the hand (ISO 13855's walking speed 1.6 m/s, kgp's choice for the body, and its
            upper-limb speed 2.0 m/s; 2.0 for both is the strict reading).
        sensing_noise_m: with ``bounded``, the largest error [m] of each sensed joint position.
        sensing_latency_s: with ``bounded``, the age [s] of the pose the sensor gives at a tick.
    """

    rate_hz: float = 30.0
    speed_rad_s: float = 1.0
    lookahead_s: float = 0.5
    episode_time_s: float = 30.0
    plan_time_s: float = 1.0
    replan_time_s: float = 0.04
    replan: bool = True
    rejoin: bool = True
    rejoin_clear_rad: float = 0.25
    rejoin_share: float = 0.6
    timed: bool = False
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    retreat_rad: float = 0.5
    prediction: str = "known"
    body_speed_m_s: float = 1.6
    hand_speed_m_s: float = 2.0
    sensing_noise_m: float = 0.0
    sensing_latency_s: float = 0.0

    def __post_init__(self) -> None:
        for name, lo, hi in (("rate_hz", 1.0, 1000.0), ("speed_rad_s", 1e-3, 10.0), ("lookahead_s", 0.0, 10.0),
                             ("episode_time_s", 1e-3, 3600.0), ("plan_time_s", 1e-3, 600.0), ("replan_time_s", 1e-3, 600.0),
                             ("rejoin_clear_rad", 0.0, 10.0), ("rejoin_share", 0.05, 1.0),
                             ("velocity_scale", 1e-3, 1.0), ("acceleration_scale", 1e-3, 1.0),
                             ("retreat_rad", 0.0, 10.0), ("body_speed_m_s", 0.0, 10.0), ("hand_speed_m_s", 0.0, 10.0),
                             ("sensing_noise_m", 0.0, 0.2), ("sensing_latency_s", 0.0, 1.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (lo <= value <= hi):
                raise InputError(f"{name} must be a number in [{lo:g}, {hi:g}], got {value!r}")
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "replan", bool(self.replan))
        object.__setattr__(self, "rejoin", bool(self.rejoin))
        object.__setattr__(self, "timed", bool(self.timed))
        if self.prediction not in PREDICTIONS:
            raise InputError(f"prediction must be one of {', '.join(PREDICTIONS)}, got {self.prediction!r}")
        if self.prediction == "bounded" and not self.timed:
            raise InputError("the bounded prediction needs timed execution (--timed): it keeps the robot's stopping distance")

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}

    @classmethod
    def from_dict(cls, data: dict) -> SimulationConfig:
        """The config a file recorded (:meth:`to_dict`); ``time_limit_s``, the episode time's old name, read too."""
        values = dict(data)
        if "time_limit_s" in values:
            values.setdefault("episode_time_s", values.pop("time_limit_s"))
        return cls(**values)
