"""The sensor model: beam-origin convention, rolling shutter, returns, noise and channels."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.sim.channels import Lighting
from lidarenh.sim.geometry import sim_geometry
from lidarenh.sim.motion import LinePath, SensorMotion
from lidarenh.sim.primitives.raycast import ScanView, cast_rays
from lidarenh.sim.primitives.shapes import Box, Cylinder, Ellipsoid, HeightField, Plane, Room
from lidarenh.sim.scan import ScanSimulator
from lidarenh.sim.scene import Scene
from lidarenh.sim.textures import Material

GEOMETRY = sim_geometry("os0-128", 512, 10.0)
INDOOR = Lighting(False, lamps=np.array([[0.0, 0.0, 2.8]]))
OUTDOOR = Lighting(True, sun_direction=np.array([0.0, 0.6, 0.8]))


def _scene(prims, lighting=INDOOR, speed=0.0, height=1.0) -> Scene:
    motion = SensorMotion(LinePath((0.0, 0.0), speed), height, yaw="fixed")
    return Scene("test", prims, lighting, motion)


def _room(floor=0.4, walls=0.5, half=(6.0, 4.0, 1.5)) -> Room:
    return Room(
        (0.0, 0.0, half[2]),
        half,
        floor=Material("flat", floor),
        walls=Material("flat", walls),
        ceiling=Material("flat", walls),
    )


def _room_face_distance(points: np.ndarray, half) -> np.ndarray:
    """Distance of world points to the nearest face of the room standing on z = 0."""
    c = np.array([0.0, 0.0, half[2]])
    return np.min(np.abs(np.abs(points - c) - np.asarray(half)), axis=1)


def test_primitives_hit_where_geometry_says():
    o = np.zeros((1, 3))
    x = np.array([[1.0, 0.0, 0.0]])
    assert Box((5.0, 0.0, 0.0), (1.0, 1.0, 1.0)).intersect(o, x)[0] == pytest.approx(4.0)
    assert Room((0.0, 0.0, 0.0), (3.0, 2.0, 1.0)).intersect(o, x)[0] == pytest.approx(3.0)
    assert Cylinder(4.0, 0.0, 0.5, -1.0, 1.0).intersect(o, x)[0] == pytest.approx(3.5)
    assert Cylinder(4.0, 0.0, 0.5, 1.0, 2.0).intersect(o, x)[0] == np.inf  # below it
    assert Ellipsoid((0.0, 0.0, 5.0), (1.0, 1.0, 2.0)).intersect(o, np.array([[0.0, 0, 1]]))[
        0
    ] == pytest.approx(3.0)
    down = np.array([[0.6, 0.0, -0.8]])
    assert Plane((0.0, 0.0, 1.0), -2.0).intersect(o, down)[0] == pytest.approx(2.5)
    hf = HeightField(-2.0, np.array([0.3]), np.array([0.5]), np.array([0.2]), np.array([0.1]))
    t = hf.intersect(o, down)[0]
    p = t * down[0]
    assert p[2] == pytest.approx(hf.height(np.array([p[0]]), np.array([p[1]]))[0], abs=0.005)


def test_range_from_beam_origin_reproduces_the_hit_point():
    """range = distance from the beam origin + beam_origin_m, so geometry.xyz(range) is exact."""
    scene = _scene([_room(), Box((2.0, 1.0, 0.8), (0.3, 0.4, 0.8))])
    hits, _, poses = ScanSimulator(scene, GEOMETRY).hits(0.0)
    rng = hits.distance + GEOMETRY.beam_origin_m
    assert np.isfinite(rng).all()
    xyz = GEOMETRY.xyz(rng).astype(np.float64)  # sensor frame; the pose is static
    world = xyz @ poses[0, :3, :3].T + poses[0, :3, 3]
    np.testing.assert_allclose(world, hits.point, atol=2e-5)


def test_rolling_shutter_points_follow_each_column_pose():
    half = (30.0, 20.0, 3.0)
    sim = ScanSimulator(_scene([_room(half=half)], speed=5.0), GEOMETRY)
    scan = sim.scan(0.0, np.random.default_rng(0))
    valid = scan.range_mm > 0
    columns = sim.scene.poses(scan.column_time_ns * 1e-9)[GEOMETRY.measurement_columns()]
    per_column = np.einsum("hwij,hwj->hwi", columns[..., :3, :3], scan.xyz) + columns[..., :3, 3]
    at_start = scan.xyz @ scan.pose[:3, :3].T + scan.pose[:3, 3]
    good = _room_face_distance(per_column[valid], half)
    skewed = _room_face_distance(at_start[valid], half)
    assert np.percentile(good, 99) < 0.08  # range noise only
    assert np.percentile(skewed, 99) > 0.3  # 5 m/s x 0.1 s sweep: up to half a metre off


def test_no_return_on_sky_beyond_range_and_at_grazing_incidence():
    scene = _scene([Plane((0.0, 0.0, 1.0), 0.0, Material("flat", 0.9))], OUTDOOR, height=1.0)
    scan = ScanSimulator(scene, GEOMETRY).scan(0.0, np.random.default_rng(1))
    valid = scan.range_mm > 0
    altitude = GEOMETRY.beam_altitude_deg
    assert not valid[altitude > 0].any()  # sky
    assert valid[altitude < -10].all()  # the ground close by: always a return
    assert scan.range[valid].max() <= 50.2  # OS0 rated range
    assert not valid[(altitude < 0) & (altitude > -3.0)].any()  # grazing / beyond 50 m
    assert (scan.near_ir[altitude > 0] > 0).all()  # ambient is measured without a return
    assert (scan.signal[~valid] == 0).all() and (scan.reflectivity[~valid] == 0).all()


def test_very_dark_surfaces_give_no_return():
    scene = _scene([_room(floor=0.5, walls=0.01)])
    hits, _, _ = ScanSimulator(scene, GEOMETRY).hits(0.0)
    scan = ScanSimulator(scene, GEOMETRY).scan(0.0, np.random.default_rng(2))
    floor = hits.normal[..., 2] > 0.5
    valid = scan.range_mm > 0
    assert valid[floor].mean() > 0.95
    assert not valid[~floor].any()


def test_signal_range_noise_and_reflectivity_follow_the_physics():
    half = (12.0, 8.0, 1.5)
    scene = _scene([_room(floor=0.2, walls=0.6, half=half)])
    sim = ScanSimulator(scene, GEOMETRY)
    hits, directions, _ = sim.hits(0.0)
    scan = sim.scan(0.0, np.random.default_rng(3))
    valid = scan.range_mm > 0
    facing = -np.einsum("hwk,hwk->hw", hits.normal, directions) > 0.7
    true = hits.distance + GEOMETRY.beam_origin_m
    err = (scan.range - true)[valid]
    assert 0.003 < err.std() < 0.03  # cm level
    near, far = valid & (true < 3.0), valid & (true > 9.0)
    assert (scan.range - true)[far].std() > (scan.range - true)[near].std()
    floor = valid & (hits.normal[..., 2] > 0.5)
    signal_by_range = [
        np.median(scan.signal[floor & (true > a) & (true < b)])
        for a, b in ((1.5, 2.5), (3, 4), (6, 8))
    ]
    assert signal_by_range[0] > signal_by_range[1] > signal_by_range[2] > 0
    walls = valid & (np.abs(hits.normal[..., 2]) < 0.5)
    ratio = np.median(scan.reflectivity[walls & facing]) / np.median(
        scan.reflectivity[floor & facing]
    )
    assert 2.5 < ratio < 3.5  # albedo 0.6 vs 0.2 at similar (near-normal) incidence


def test_near_field_flattens_the_signal_closer_than_r0_and_nothing_else():
    """With near_field_m = 5 the signal of the floor closer than 5 m no longer grows as
    1/range^2 (signal x range^2 falls as range^2 / 25 there), beyond 5 m (floor, walls) it is
    the inverse-square law's; reflectivity (range-calibrated) and ranges are unchanged."""
    half = (12.0, 8.0, 1.5)
    scene = _scene([_room(floor=0.2, walls=0.6, half=half)])
    plain, near = ScanSimulator(scene, GEOMETRY), ScanSimulator(scene, GEOMETRY, 5.0)
    hits, directions, _ = plain.hits(0.0)
    a, b = plain.scan(0.0, np.random.default_rng(3)), near.scan(0.0, np.random.default_rng(3))
    true = hits.distance + GEOMETRY.beam_origin_m
    both = (a.range_mm > 0) & (b.range_mm > 0)
    for lo, hi in ((1.5, 2.5), (3.0, 4.0), (6.0, 8.0), (9.0, 11.0)):
        band = both & (true > lo) & (true < hi)
        assert band.sum() > 100, (lo, hi)
        ratio = np.median(b.signal[band]) / np.median(a.signal[band])
        mid = (lo + hi) / 2
        expected = min(mid, 5.0) ** 2 / 25.0
        assert ratio == pytest.approx(expected, rel=0.25), (lo, hi, ratio)
    assert abs(np.median(b.reflectivity[both]) - np.median(a.reflectivity[both])) <= 2
    assert np.abs(b.range[both] - a.range[both]).max() < 0.2  # noise only
    plain_again = ScanSimulator(scene, GEOMETRY, 0.0).scan(0.0, np.random.default_rng(3))
    assert np.array_equal(plain_again.signal, a.signal)  # 0: the law as before, same bytes


def test_culling_changes_nothing():
    """Culled casting equals testing every primitive against every ray."""
    prims = [
        _room(),
        Box((2.0, 1.0, 0.8), (0.3, 0.4, 0.8)),
        Cylinder(-2.0, -1.0, 0.2, 0.0, 3.0),
        Ellipsoid((1.0, -2.0, 2.0), (0.5, 0.5, 0.4)),
    ]
    sim = ScanSimulator(_scene(prims, speed=1.0), GEOMETRY)
    hits, _, _ = sim.hits(0.3)
    origins, directions, _ = sim.rays(0.3)
    everything = ScanView(
        np.zeros(3), np.eye(3), sim.column_azimuth, sim.row_altitude, 1e9, np.pi, 1e9
    )
    full = cast_rays(prims, origins, directions, everything)
    np.testing.assert_array_equal(hits.primitive, full.primitive)
    np.testing.assert_array_equal(hits.distance, full.distance)
