"""Indoor scenes: `lab-easy`, `lab-hard`, `hall`, `corridor`. Lit by dim lamps."""

from __future__ import annotations

import numpy as np

from lidarenh.sim.channels import Lighting
from lidarenh.sim.motion import LoopPath, SensorMotion, ShuttlePath
from lidarenh.sim.primitives.shapes import Box, Cylinder, Room
from lidarenh.sim.scene import Scene
from lidarenh.sim.textures import Material


def _room(
    half: tuple[float, float, float],
    seed: int,
    spacing: float,
    mix: tuple[float, float, float] = (0.45, 0.65, 0.8),
) -> Room:
    """A room standing on z = 0: tiled floor, walls with posters/doors/signs, tiled ceiling."""
    return Room(
        center=(0.0, 0.0, half[2]),
        half=half,
        floor=Material("tiles", 0.35, 0.3, 0.4, seed, {"tile": 0.5}),
        walls=Material("posters", 0.6, 0.15, 0.5, seed + 1, {"spacing": spacing, "mix": mix}),
        ceiling=Material("tiles", 0.7, 0.1, 0.5, seed + 2, {"tile": 0.6, "grout": 0.02}),
    )


def _table(x: float, y: float, yaw: float, seed: int) -> list:
    """Table top on two side panels, with a monitor."""
    c, s = np.cos(yaw), np.sin(yaw)
    wood = Material("streaks", 0.45, 0.4, 0.2, seed)
    parts = [Box((x, y, 0.74), (0.8, 0.4, 0.02), yaw, wood)]
    for side in (-1, 1):
        parts.append(
            Box(
                (x + side * 0.75 * c, y + side * 0.75 * s, 0.36),
                (0.02, 0.38, 0.36),
                yaw,
                Material("noise", 0.3, 0.2, 0.3, seed + 1),
            )
        )
    parts.append(
        Box((x, y, 0.95), (0.28, 0.03, 0.18), yaw, Material("noise", 0.06, 0.3, 0.1, seed))
    )
    return parts


def _chair(x: float, y: float, yaw: float, seed: int) -> list:
    c, s = np.cos(yaw), np.sin(yaw)
    mat = Material("noise", 0.2, 0.4, 0.1, seed)
    return [
        Box((x, y, 0.45), (0.23, 0.23, 0.04), yaw, mat),
        Box((x - 0.22 * c, y - 0.22 * s, 0.75), (0.03, 0.22, 0.28), yaw, mat),
        Cylinder(x, y, 0.03, 0.0, 0.43, Material("noise", 0.5, 0.1, 0.3, seed)),
    ]


def _lab(rng: np.random.Generator, clutter: bool) -> list:
    """An 8 x 6 x 3 m lab: tables, chairs, shelves, cabinets, ceiling ducts (+ clutter)."""
    prims: list = [_room((4.0, 3.0, 1.5), 20, 3.0, (0.35, 0.6, 0.72))]
    seed = 30
    for x, y, yaw in ((-2.9, 2.3, 0.0), (0.6, 2.4, 0.0), (3.3, -1.5, np.pi / 2)):
        prims += _table(x, y, yaw, seed)
        prims += _chair(x + 0.3, y - 0.7 if yaw == 0 else y, np.pi / 2, seed + 5)
        seed += 10
    for x in (-3.2, -1.6):  # shelves on the -y wall, with boxes on them
        prims.append(
            Box((x, -2.75, 1.0), (0.7, 0.22, 1.0), 0.0, Material("streaks", 0.5, 0.5, 0.15, seed))
        )
        seed += 1
    prims.append(
        Box((3.65, 1.8, 0.9), (0.3, 0.5, 0.9), 0.0, Material("noise", 0.55, 0.2, 0.4, seed))
    )
    prims.append(
        Box((0.0, 1.0, 2.85), (3.8, 0.12, 0.08), 0.0, Material("noise", 0.5, 0.2, 0.5, seed))
    )
    prims.append(Cylinder(-3.7, -0.5, 0.08, 0.0, 3.0, Material("noise", 0.45, 0.2, 0.3, seed)))
    if clutter:
        for i in range(18):  # crates and boxes on the floor, away from the loop
            while True:
                p = rng.uniform((-3.7, -2.7), (3.7, 2.7))
                if (p[0] / 2.6) ** 2 + (p[1] / 1.9) ** 2 > 1.0 and abs(p[1]) < 2.5:
                    break
            size = rng.uniform(0.15, 0.45, 3)
            prims.append(
                Box(
                    (p[0], p[1], size[2]),
                    tuple(size),
                    rng.uniform(0, np.pi),
                    Material("noise", rng.uniform(0.2, 0.8), 0.4, 0.2, 200 + i),
                )
            )
        for i in range(4):
            prims += _chair(
                rng.uniform(-3.5, 3.5),
                2.65 * rng.choice([-1, 1]),
                rng.uniform(0, 2 * np.pi),
                300 + i,
            )
    return prims


LAB_LAMPS = np.array([[x, y, 2.9] for x in (-2.0, 2.0) for y in (-1.5, 1.5)])


def lab_easy(rng: np.random.Generator, duration_s: float) -> Scene:
    """Furnished lab, slow smooth loop (0.4 m/s) at hand height."""
    motion = SensorMotion(
        LoopPath((0.0, 0.0), (1.6, 1.0), 22.0), 1.2, wobble_deg=(1.0, 1.0, 2.0), bob=0.01
    )
    return Scene(
        "lab-easy",
        _lab(rng, clutter=False),
        Lighting(False, lamps=LAB_LAMPS, lamp_power=180.0),
        motion,
    )


def lab_hard(rng: np.random.Generator, duration_s: float) -> Scene:
    """The lab with clutter and fast, swaying motion (1.4 m/s, +-12 deg yaw sway)."""
    motion = SensorMotion(
        LoopPath((0.0, 0.0), (1.7, 1.1), 6.5),
        1.2,
        wobble_deg=(5.0, 5.0, 12.0),
        wobble_hz=(0.7, 0.9, 0.5),
        bob=0.04,
    )
    return Scene(
        "lab-hard",
        _lab(rng, clutter=True),
        Lighting(False, lamps=LAB_LAMPS, lamp_power=180.0),
        motion,
    )


def hall(rng: np.random.Generator, duration_s: float) -> Scene:
    """A 40 x 24 x 9 m hall with pillars, racks and crates; a ~1 m/s loop."""
    room = _room((20.0, 12.0, 4.5), 50, 6.0, (0.25, 0.5, 0.6))
    room.floor = Material("tiles", 0.3, 0.2, 0.8, 51, {"tile": 4.0, "grout": 0.05})
    room.ceiling = Material("noise", 0.5, 0.3, 1.0, 52)
    prims: list = [room]
    seed = 60
    for x in (-12.0, -4.0, 4.0, 12.0):
        for y in (-7.0, 7.0):
            prims.append(Cylinder(x, y, 0.35, 0.0, 9.0, Material("noise", 0.5, 0.3, 0.4, seed)))
            seed += 1
    for x in (-14.0, -5.0, 6.0):  # racks along the long walls
        for y in (-10.8, 10.8):
            prims.append(
                Box((x, y, 1.6), (3.0, 0.6, 1.6), 0.0, Material("streaks", 0.45, 0.6, 0.2, seed))
            )
            seed += 1
    for i in range(14):  # crates in the ends of the hall
        x = rng.uniform(13.5, 18.5) * rng.choice([-1, 1])
        y = rng.uniform(-9, 9)
        size = rng.uniform(0.4, 1.2, 3)
        prims.append(
            Box(
                (x, y, size[2]),
                tuple(size),
                rng.uniform(0, np.pi),
                Material("noise", rng.uniform(0.25, 0.7), 0.4, 0.3, 100 + i),
            )
        )
    lamps = np.array([[x, y, 8.5] for x in (-15.0, -5.0, 5.0, 15.0) for y in (-5.0, 5.0)])
    motion = SensorMotion(
        LoopPath((0.0, 0.0), (9.0, 4.0), 45.0), 1.5, wobble_deg=(1.0, 1.0, 2.0), bob=0.01
    )
    return Scene("hall", prims, Lighting(False, lamps=lamps, lamp_power=2000.0), motion)


def corridor(rng: np.random.Generator, duration_s: float) -> Scene:
    """A 400 m corridor, 2.4 m wide: flat walls, floor and ceiling, textured with posters,
    door frames and signs. The sensor shuttles along the axis with a smoothly varying speed
    (0 to 1.6 m/s), so a constant-velocity guess is not enough."""
    room = _room((200.0, 1.2, 1.4), 70, 2.5)
    room.floor = Material("noise", 0.3, 0.3, 0.3, 71)
    lamps = np.array([[x, 0.0, 2.75] for x in np.arange(-195.0, 196.0, 5.0)])
    motion = SensorMotion(
        ShuttlePath((-15.0, -0.2), 15.0, 60.0, sway=0.15, sway_period_s=9.0),
        1.3,
        yaw="fixed",
        wobble_deg=(1.5, 1.5, 3.0),
        bob=0.02,
    )
    return Scene("corridor", [room], Lighting(False, lamps=lamps, lamp_power=120.0), motion)
