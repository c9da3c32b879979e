"""Why a robot at rest was touched: whether a way out existed under the bound (issue 26's classification).

A robot at rest under the bounded prediction can start only where each capsule of the arm is farther than
its reach over a step from rest, its stop and a tick at rest, ``v_h (L + 3 dt) + e_h`` (the restart
distance; :meth:`kgp.simulate.prediction.BoundedPrediction.restart_slack`). :func:`classify_hold` takes an
episode's first contact while holding and the hold before it (from the robot's last moving tick to that
contact) and asks the true arm whether the robot could have started at any tick of it:

* ``never-moved``: the robot did not move before the contact, and the arm never left the restart
  distance of its start: no way out existed;
* ``came-to-rest-within-R``: the arm stayed within the restart distance all through the hold: from the
  moment it came to rest there, no way out existed under the bound (the decision that failed is the
  earlier one, to stop there);
* ``way-out-existed``: the arm was beyond the restart distance at some tick of the hold: the robot could
  have started (whether a clear way out followed is not decided here).
"""

from __future__ import annotations

import numpy as np


def restart_reach(separation, poses: np.ndarray, config) -> np.ndarray:
    """Each capsule's reach [m] over a restart with the arm at ``poses`` (M, 4, 3): ``v_h (L + 3 dt) + e_h``, (M, 3)
    (the noise term ``e_h = e (1 + 2 l_h / D)`` with ``D`` the true segment's length less ``2 e``)."""
    speeds = np.array([config.body_speed_m_s, config.body_speed_m_s, config.hand_speed_m_s])
    e = config.sensing_noise_m
    spans = np.linalg.norm(np.diff(poses, axis=1), axis=2) - 2 * e
    noise = e * (1 + 2 * separation.lengths[None] / np.maximum(spans, 1e-3)) if e > 0 else np.zeros(spans.shape)
    return speeds[None] * (config.sensing_latency_s + 3 * config.dt) + noise


def classify_hold(result, separation, motion, config) -> dict | None:
    """The first holding contact of ``result`` (an :class:`~kgp.simulate.result.EpisodeResult`) classified against
    the true ``motion`` with ``separation`` (:class:`kgp.simulate.separation.Separation`); None without one.

    Returns ``{"class", "first_contact_s", "rested_s", "gap_at_rest_m", "ticks_above_R"}``: the class (module
    docstring), the contact's time, when the robot last moved before it (NaN: never), its true separation
    then, and how many ticks of the hold had the arm beyond the restart distance."""
    holding = np.flatnonzero(result.contact_ticks & ~result.moving)
    if not len(holding):
        return None
    first = int(holding[0])
    moved = np.flatnonzero(result.moving[:first])
    rest_from = int(moved[-1]) if len(moved) else 0
    ticks = np.arange(rest_from, first + 1)
    poses = motion.at(result.times[ticks])
    apart = separation.to_poses(result.configurations[ticks], poses)
    slack = (apart - restart_reach(separation, poses, config)).min(axis=1)
    above = int(np.count_nonzero(slack[1:] > 0))
    if above:
        kind = "way-out-existed"
    else:
        kind = "never-moved" if not len(moved) else "came-to-rest-within-R"
    return {"class": kind, "first_contact_s": float(result.times[first] - result.times[0]),
            "rested_s": float(result.times[rest_from] - result.times[0]) if len(moved) else float("nan"),
            "gap_at_rest_m": float(apart[0].min()), "ticks_above_R": above}
