"""Outdoor scenes: `road` (street canyon) and `forest` (trees on uneven ground). Sunlit."""

from __future__ import annotations

import numpy as np

from lidarenh.sim.channels import Lighting
from lidarenh.sim.motion import LinePath, LoopPath, SensorMotion
from lidarenh.sim.primitives.shapes import Box, Cylinder, Ellipsoid, HeightField, Plane
from lidarenh.sim.scene import Scene
from lidarenh.sim.textures import Material

SUN = np.array([0.45, 0.3, 0.84]) / np.linalg.norm([0.45, 0.3, 0.84])

# street layout across the road centre line, metres
ROAD = {
    "y0": 0.0,
    "x0": 0.0,
    "amplitude": 1.0,
    "wavelength": 120.0,
    "half_width": 3.5,
    "parking": 2.0,
    "sidewalk": 8.0,
}


def _tree(rng: np.random.Generator, x: float, y: float, ground: float, seed: int) -> list:
    """Trunk plus a porous canopy; the canopy starts well above head height."""
    radius, height = rng.uniform(0.12, 0.35), rng.uniform(6.0, 14.0)
    crown = rng.uniform(1.5, 3.0)
    trunk = Cylinder(
        x,
        y,
        radius,
        ground - 0.5,
        ground + height,
        Material("streaks", rng.uniform(0.2, 0.35), 0.6, 0.3, seed),
    )
    canopy = Ellipsoid(
        (x, y, ground + height),
        (crown, crown, rng.uniform(1.8, 3.5)),
        0.45,
        Material("noise", rng.uniform(0.4, 0.6), 0.5, 0.4, seed + 1),
    )
    return [trunk, canopy]


def road(rng: np.random.Generator, duration_s: float) -> Scene:
    """A street: lanes with markings, parked cars, sidewalks with poles, signs and trees,
    building blocks on both sides; the car drives the right lane at 4 m/s."""
    speed = 4.0
    x_end = speed * duration_s + 70.0

    def centre(x):
        return ROAD["y0"] + ROAD["amplitude"] * np.sin(
            2 * np.pi * (x - ROAD["x0"]) / ROAD["wavelength"]
        )

    prims: list = [Plane((0.0, 0.0, 1.0), 0.0, Material("road", 0.09, 0.3, 0.2, 1, dict(ROAD)))]
    seed = 10
    for side in (-1.0, 1.0):
        x = -70.0
        while x < x_end:  # building blocks
            length, gap = rng.uniform(8, 25), rng.uniform(2, 8)
            depth, height = rng.uniform(8, 15), rng.uniform(6, 20)
            xc = x + length / 2
            yc = centre(xc) + side * (ROAD["sidewalk"] + 1.0 + depth / 2)
            mat = Material(
                "facade",
                rng.uniform(0.25, 0.6),
                0.35,
                0.6,
                seed,
                {"cell_w": rng.uniform(2.5, 4.0), "cell_h": rng.uniform(3.0, 3.6)},
            )
            prims.append(Box((xc, yc, height / 2), (length / 2, depth / 2, height / 2), 0.0, mat))
            x += length + gap
            seed += 1
        x = -70.0 + rng.uniform(0, 10)
        while x < x_end:  # poles with signs, and street trees between them
            y = centre(x) + side * (ROAD["half_width"] + ROAD["parking"] + 1.5)
            prims.append(Cylinder(x, y, 0.09, 0.0, 7.0, Material("noise", 0.4, 0.2, 0.3, seed)))
            if rng.random() < 0.5:
                prims.append(
                    Box((x, y - side * 0.12, 2.6), (0.3, 0.03, 0.3), 0.0, Material("flat", 1.8))
                )
            if rng.random() < 0.6:
                prims += _tree(rng, x + 9.0, y + side * 0.5, 0.0, seed + 2)
            x += rng.uniform(18, 26)
            seed += 3
        x = -70.0
        while x < x_end:  # parked cars
            if rng.random() < 0.55:
                y = centre(x) + side * (ROAD["half_width"] + ROAD["parking"] / 2)
                prims.append(
                    Box(
                        (x, y, 0.75),
                        (2.2, 0.9, 0.75),
                        rng.uniform(-0.05, 0.05),
                        Material("car", rng.uniform(0.1, 0.7), 0.15, 0.5, seed),
                    )
                )
            x += rng.uniform(5.5, 8.0)
            seed += 1
    path = LinePath(
        (0.0, ROAD["y0"] - ROAD["half_width"] / 2), speed, ROAD["amplitude"], ROAD["wavelength"]
    )
    motion = SensorMotion(path, 1.9, wobble_deg=(0.6, 0.8, 0.3), wobble_hz=(0.9, 0.7, 0.2))
    return Scene("road", prims, Lighting(True, sun_direction=SUN), motion)


def forest(rng: np.random.Generator, duration_s: float) -> Scene:
    """Trees and bushes on rolling ground; a walker loops at ~1 m/s (12 m in 12 s)."""
    angles = rng.uniform(0, 2 * np.pi, 3)
    k = 2 * np.pi / np.array([25.0, 11.0, 4.5])
    ground = HeightField(
        0.0,
        np.array([0.35, 0.2, 0.07]),
        k * np.cos(angles),
        k * np.sin(angles),
        rng.uniform(0, 2 * np.pi, 3),
        Material("noise", 0.3, 0.6, 0.6, 3),
    )
    path = LoopPath((0.0, 0.0), (7.0, 4.5), 37.0)
    lap = path.position(np.linspace(0, 37.0, 240))
    prims: list = [ground]
    trees: list[np.ndarray] = []
    for _ in range(4000):
        if len(trees) >= 80:
            break
        p = rng.uniform(-35, 35, 2)
        if np.min(np.linalg.norm(lap - p, axis=1)) < 1.6:
            continue  # keep the walking path free
        if trees and np.min(np.linalg.norm(np.array(trees) - p, axis=1)) < 3.0:
            continue
        trees.append(p)
        z = float(ground.height(np.array([p[0]]), np.array([p[1]]))[0])
        prims += _tree(rng, p[0], p[1], z, 100 + 2 * len(trees))
    for i in range(25):  # undergrowth
        p = rng.uniform(-25, 25, 2)
        if np.min(np.linalg.norm(lap - p, axis=1)) < 1.5:
            continue
        z = float(ground.height(np.array([p[0]]), np.array([p[1]]))[0])
        r = rng.uniform(0.4, 0.9)
        prims.append(
            Ellipsoid(
                (p[0], p[1], z + 0.3 * r),
                (r, r, 0.7 * r),
                0.3,
                Material("noise", 0.45, 0.5, 0.3, 400 + i),
            )
        )
    motion = SensorMotion(path, 1.6, wobble_deg=(2.0, 2.0, 4.0), bob=0.025)
    return Scene("forest", prims, Lighting(True, sun_direction=SUN), motion, ground=ground.height)
