"""Synthetic Ouster sequences with exact ground truth (the embedded default data source).

``simulate_sequence(scene, scans, out=...)`` writes a ROS bag (ROS1 TIERS layout or ROS2
ouster-ros layout) plus a TUM file; ``simulate_scans`` yields the same scans in memory.
"""

from lidarenh.sim.scenes import SCENES, build_scene
from lidarenh.sim.sequence import simulate_sequence
from lidarenh.sim.stream import simulate_scans

__all__ = ["SCENES", "build_scene", "simulate_scans", "simulate_sequence"]
