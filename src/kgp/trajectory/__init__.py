"""Timed trajectories: a checked path -> motion in time within joint limits -> files a
controller takes (CSV, ROS JointTrajectory JSON, URScript).

A later stage than :mod:`kgp.planner`: it reads path files and never the reverse.
"""

from kgp.trajectory.export import FORMATS, Checked, format_for, write_trajectory
from kgp.trajectory.limits import Limits, arrival_times, optimal_duration, rest_to_rest_time
from kgp.trajectory.timing import Trajectory, distance_to_polyline, time_parameterise

__all__ = [
    "FORMATS", "Checked", "Limits", "Trajectory", "arrival_times", "distance_to_polyline", "format_for", "optimal_duration",
    "rest_to_rest_time", "time_parameterise", "write_trajectory",
]
