"""Synthetic Ouster sequences with exact ground truth (the embedded default data source)."""

from lidarenh.sim.scenes import SCENES, build_scene
from lidarenh.sim.sequence import simulate_sequence

__all__ = ["SCENES", "build_scene", "simulate_sequence"]
