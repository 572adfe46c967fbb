"""The built-in scenes, after the paper's sequences, and the registry that builds them by name.

- road: street with buildings, poles, signs, parked cars, trees; a car at 4 m/s, roof height.
- forest: trunks and porous canopies on uneven ground, bushes; a walker, ~1 m/s (12 m in 12 s).
- lab-easy: furnished 8 x 6 m room; slow loop, 0.4 m/s.
- lab-hard: the same room with clutter; fast swaying loop, 1.4 m/s.
- hall: 40 x 24 m hall with pillars, racks and crates; loop, ~1 m/s.
- corridor: 400 m long, flat walls with posters, doors and signs; shuttle along the axis.

The corridor is geometrically degenerate: within the sensor's 50 m nothing changes along its
axis except the texture, so ICP on points cannot observe motion along it while image keypoints
on the posters can.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lidarenh.errors import ConfigError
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


def _builders() -> dict[str, Callable[[np.random.Generator, float], Scene]]:
    from lidarenh.sim import scenes_indoor, scenes_outdoor

    return {
        "road": scenes_outdoor.road,
        "forest": scenes_outdoor.forest,
        "lab-easy": scenes_indoor.lab_easy,
        "lab-hard": scenes_indoor.lab_hard,
        "hall": scenes_indoor.hall,
        "corridor": scenes_indoor.corridor,
    }


SCENES = ("road", "forest", "lab-easy", "lab-hard", "hall", "corridor")


def build_scene(name: str, seed: int = 0, duration_s: float = 60.0) -> Scene:
    """Build scene `name` with layout seed `seed`, large enough for `duration_s` of motion."""
    builders = _builders()
    if name not in builders:
        raise ConfigError(f"unknown scene {name!r}: expected one of {', '.join(SCENES)}")
    return builders[name](np.random.default_rng(seed), float(duration_s))
