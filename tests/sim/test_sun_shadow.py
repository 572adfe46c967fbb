"""Sunlit vs shaded surfaces outdoors: a box casts a shadow on the ground where the geometry
says, shaded ground gets the sky's near-IR only, indoors nothing is shaded."""

from __future__ import annotations

import numpy as np

from lidarenh.sim.channels import Lighting, sun_shadow
from lidarenh.sim.geometry import sim_geometry
from lidarenh.sim.motion import LinePath, SensorMotion
from lidarenh.sim.primitives.shapes import Box, Plane
from lidarenh.sim.scan import ScanSimulator
from lidarenh.sim.scene import Scene
from lidarenh.sim.textures import Material

GEOMETRY = sim_geometry("os0-32", 512, 10.0)
SUN = np.array([0.6, 0.0, 0.8])  # low in +x: shadows fall towards -x
OUTDOOR = Lighting(True, sun_direction=SUN)


def _scene(lighting: Lighting) -> Scene:
    ground = Plane((0.0, 0.0, 1.0), 0.0, Material("flat", 0.5, 0.0))
    # a 2 m tall wall 3 m in +x of the sensor: its shadow on the ground reaches x = 3 - 1.5
    wall = Box((3.0, 0.0, 1.0), (0.1, 4.0, 1.0), material=Material("flat", 0.5, 0.0))
    motion = SensorMotion(LinePath((0.0, 0.0), 0.0), 1.0, yaw="fixed")
    return Scene("shadow", [ground, wall], lighting, motion)


def test_wall_shades_the_ground_behind_it_towards_the_sensor():
    sim = ScanSimulator(_scene(OUTDOOR), GEOMETRY)
    hits, _, _ = sim.hits(0.0)
    shade = sun_shadow(sim.scene.primitives, hits, OUTDOOR)
    x, y, z = hits.point[..., 0], hits.point[..., 1], hits.point[..., 2]
    ground = np.isfinite(hits.distance) & (z < 0.01)
    # the wall's shadow: x between 3 - 2 * 0.6 / 0.8 - 0.1 = 1.4 and the wall, |y| < 4
    inside = ground & (x > 1.6) & (x < 2.8) & (np.abs(y) < 3.5)
    outside = ground & ((x < 1.2) | (np.abs(y) > 4.5))
    assert inside.sum() > 20 and outside.sum() > 100
    assert shade[inside].all()
    assert not shade[outside].any()
    # the wall's face towards the sun (+x side) is lit; its side towards the sensor is not
    # facing the sun at all, so it is not "shaded" either (no direct sun on it anyway)
    assert not shade[~np.isfinite(hits.distance)].any()


def test_shade_keeps_only_the_sky_term_of_near_ir():
    sim = ScanSimulator(_scene(OUTDOOR), GEOMETRY)
    scan = sim.scan(0.0, np.random.default_rng(0))
    hits, _, _ = sim.hits(0.0)
    x, y, z = hits.point[..., 0], hits.point[..., 1], hits.point[..., 2]
    ground = np.isfinite(hits.distance) & (z < 0.01)
    shaded = ground & (x > 1.6) & (x < 2.8) & (np.abs(y) < 3.5)
    lit = ground & (x < 1.2) & (x > -3.0)
    # albedo 0.5: sun 2500 x 0.8 + sky 700 on the lit ground, the sky alone in the shade
    sky_only = 8.0 + 0.5 * 700.0
    sunlit = sky_only + 0.5 * 2500.0 * 0.8
    assert abs(np.median(scan.near_ir[shaded]) - sky_only) < 0.1 * sky_only
    assert abs(np.median(scan.near_ir[lit]) - sunlit) < 0.1 * sunlit


def test_indoors_nothing_is_shaded():
    lamps = Lighting(False, lamps=np.array([[0.0, 0.0, 2.8]]))
    sim = ScanSimulator(_scene(lamps), GEOMETRY)
    hits, _, _ = sim.hits(0.0)
    assert sun_shadow(sim.scene.primitives, hits, lamps) is None
