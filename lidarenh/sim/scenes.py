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

import numpy as np

from lidarenh.errors import ConfigError
from lidarenh.sim import scenes_indoor, scenes_outdoor
from lidarenh.sim.scene import Scene

# name -> builder(layout rng, duration_s) -> Scene, in the paper's order
BUILDERS: dict[str, Callable[[np.random.Generator, float], Scene]] = {
    "road": scenes_outdoor.road,
    "forest": scenes_outdoor.forest,
    "lab-easy": scenes_indoor.lab_easy,
    "lab-hard": scenes_indoor.lab_hard,
    "hall": scenes_indoor.hall,
    "corridor": scenes_indoor.corridor,
}
SCENES = tuple(BUILDERS)


def build_scene(name: str, seed: int = 0, duration_s: float = 60.0) -> Scene:
    """Build scene `name` with layout seed `seed`, large enough for `duration_s` of motion."""
    if name not in BUILDERS:
        raise ConfigError(f"unknown scene {name!r}: expected one of {', '.join(SCENES)}")
    return BUILDERS[name](np.random.default_rng(seed), float(duration_s))
