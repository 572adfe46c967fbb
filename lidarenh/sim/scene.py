"""A simulated place: its primitives, light, sensor motion and optional terrain.

The scene builders (lidarenh.sim.scenes_indoor, scenes_outdoor) return a Scene; the registry
that builds one by name is lidarenh.sim.scenes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lidarenh.sim.channels import Lighting
from lidarenh.sim.motion import SensorMotion


@dataclass
class Scene:
    """Geometry, light and sensor motion of one simulated place.

    Attributes:
        name: registry name.
        primitives: shapes with materials (lidarenh.sim.primitives.shapes).
        lighting: ambient light model.
        motion: the sensor's trajectory.
        ground: optional ``(x, y) -> z`` terrain height the carrier walks on (added to the
            motion's height).
    """

    name: str
    primitives: list
    lighting: Lighting
    motion: SensorMotion
    ground: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None

    def poses(self, t: np.ndarray) -> np.ndarray:
        """(N,) seconds -> (N, 4, 4) world <- sensor poses, terrain-following if needed."""
        poses = self.motion.poses(t)
        if self.ground is not None:
            poses[:, 2, 3] += self.ground(poses[:, 0, 3], poses[:, 1, 3])
        return poses

    def lamps_near(self, position: np.ndarray, radius: float) -> Lighting:
        """The lighting with only the lamps within `radius` m (indoor scenes with many lamps)."""
        light = self.lighting
        if light.outdoor or light.lamps is None:
            return light
        lamps = np.asarray(light.lamps).reshape(-1, 3)
        near = np.linalg.norm(lamps - position, axis=1) < radius
        return Lighting(False, lamps=lamps[near], lamp_power=light.lamp_power, dark=light.dark)
