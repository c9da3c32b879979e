"""Executing a plan among a moving worker's arm, with re-planning (issue #7, paper section V-B)."""

from kgp.simulate.episode import EpisodeResult, Replan, SimulationConfig, simulate

__all__ = ["EpisodeResult", "Replan", "SimulationConfig", "simulate"]
