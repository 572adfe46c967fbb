"""Spherical projection of unorganized clouds: beam fit, pixel round trip, nearest return."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.beams import estimate_beam_count, fit_beam_altitudes
from lidarenh.sensor.elevation import point_angles
from lidarenh.sensor.projection import fit_geometry, project_unorganized

# A non-uniform 32-beam sensor: a coarse lower block and a fine upper block (like VLP-32C or
# HDL-64E, whose spacing changes across the field of view), listed top first.
ALTITUDES = np.concatenate([np.linspace(3.0, -7.5, 20), np.linspace(-9.0, -25.0, 12)])
COLUMNS = 1024


def synthetic_scan(altitudes=ALTITUDES, columns=COLUMNS, keep=0.9, seed=0):
    """Points of one revolution: every (beam, column) ray hits a wavy wall, ~10% dropped.

    Returns xyz (N, 3) float32 and the true beam and measurement column of each point.
    """
    rng = np.random.default_rng(seed)
    beam, col = np.meshgrid(np.arange(len(altitudes)), np.arange(columns), indexing="ij")
    beam, col = beam.ravel(), col.ravel()
    chosen = rng.random(beam.size) < keep
    beam, col = beam[chosen], col[chosen]
    azimuth = 2 * np.pi * (1 - col / columns)  # encoder angle of measurement column m
    alt = np.deg2rad(altitudes[beam])
    r = 6.0 + 2.5 * np.sin(3 * azimuth) + 0.05 * beam + rng.uniform(0, 0.5, beam.size)
    xyz = np.stack([r * np.cos(alt) * np.cos(azimuth), r * np.cos(alt) * np.sin(azimuth),
                    r * np.sin(alt)], axis=-1)
    return xyz.astype(np.float32), beam, col


def assert_round_trip(projection, xyz):
    """Every kept pixel's point projects back to that pixel with the returned geometry."""
    rows, cols = np.nonzero(projection.point_index >= 0)
    index = projection.point_index[rows, cols]
    g = projection.geometry
    r, c, rng = g.project(xyz[index].astype(np.float64))
    np.testing.assert_array_equal(r, rows)
    np.testing.assert_array_equal(np.rint(c).astype(np.int64) % g.W, cols)
    np.testing.assert_allclose(projection.range[rows, cols], rng, rtol=1e-6)
    np.testing.assert_array_equal(projection.xyz[rows, cols], xyz[index])


def test_fitted_beams_match_a_non_uniform_sensor():
    xyz, beam, col = synthetic_scan()
    p = project_unorganized(xyz, rows=32, columns=COLUMNS)
    np.testing.assert_allclose(p.geometry.beam_altitude_deg, ALTITUDES, atol=1e-3)
    assert p.geometry.H == 32 and p.geometry.W == COLUMNS
    # points fired exactly at column centres: the fitted per-ring phases are ~0
    assert not p.geometry.is_staggered and np.abs(p.geometry.beam_azimuth_deg).max() < 1e-6
    # every point is alone in its ray's pixel, at its true beam and column
    assert (p.point_index >= 0).sum() == len(xyz)
    np.testing.assert_array_equal(p.point_index[beam, col], np.arange(len(xyz)))
    assert_round_trip(p, xyz)


def test_beam_count_is_estimated_when_not_given():
    xyz, _, _ = synthetic_scan()
    assert project_unorganized(xyz, columns=COLUMNS).geometry.H == 32
    for beams in (16, 64):
        alt = np.linspace(10.0, -20.0, beams)
        pts, _, _ = synthetic_scan(alt, columns=512)
        ranges = np.linalg.norm(pts, axis=1)
        assert estimate_beam_count(point_angles(pts)[0], ranges) == beams


def test_columns_are_estimated_from_points_per_beam():
    xyz, _, _ = synthetic_scan(columns=2048, keep=0.97)
    assert fit_geometry(xyz, rows=32, columns=None).W == 2048
    scans = [synthetic_scan(columns=512, seed=s)[0] for s in range(4)]
    assert fit_geometry(scans, rows=32, columns=None).W == 512
    # a cloud cropped to a quarter of the circle still has the full-circle resolution
    xyz, _, col = synthetic_scan(columns=2048)
    assert fit_geometry(xyz[col < 512], rows=32, columns=None).W == 2048


def test_missing_lowest_beams_are_placed_below_at_the_median_spacing():
    uniform = np.linspace(15.0, -16.0, 32)  # 1 deg spacing, like a Hesai XT32
    xyz, beam, _ = synthetic_scan(uniform)
    seen = beam < 28  # the platform blocks the lowest four beams
    altitude = fit_beam_altitudes(point_angles(xyz[seen])[0], 32)
    np.testing.assert_allclose(altitude, uniform, atol=1e-3)


def test_collisions_keep_the_nearest_return():
    xyz, beam, col = synthetic_scan()
    farther = xyz[:50] * 1.7  # same rays, farther away: must lose to the originals
    nearer = xyz[50:60] * 0.5  # same rays, nearer: must win
    cloud = np.concatenate([xyz, farther, nearer])
    p = project_unorganized(cloud, rows=32, columns=COLUMNS)
    kept = set(p.point_index[p.point_index >= 0].tolist())
    n = len(xyz)
    assert kept.isdisjoint(range(n, n + 50))
    assert set(range(n + 50, n + 60)) <= kept
    assert kept.isdisjoint(range(50, 60))
    np.testing.assert_array_equal(p.point_index[beam[:50], col[:50]], np.arange(50))
    assert_round_trip(p, cloud)


def test_invalid_points_get_no_pixel_and_intensity_becomes_signal():
    xyz, beam, col = synthetic_scan()
    # mid-ring (the first valid point marks where the rings of a ring-by-ring cloud start)
    bad = slice(400, 410)
    xyz[400:405] = np.nan
    xyz[405:410] = 0.0
    intensity = np.arange(len(xyz), dtype=np.float32)
    p = project_unorganized(xyz, rows=32, columns=COLUMNS, intensity=intensity)
    assert set(p.point_index[beam[bad], col[bad]].tolist()) == {-1}
    assert np.all(p.range[beam[bad], col[bad]] == 0)
    valid = p.point_index >= 0
    np.testing.assert_array_equal(p.signal[valid], intensity[p.point_index[valid]])
    assert np.all(p.signal[~valid] == 0) and np.isfinite(p.range).all()


def test_rows_follow_the_ring_field_in_any_numbering():
    xyz, beam, col = synthetic_scan()
    numbering = np.random.default_rng(1).permutation(32)  # ring r = numbering[beam]
    p = project_unorganized(xyz, ring=numbering[beam], columns=COLUMNS)
    np.testing.assert_allclose(p.geometry.beam_altitude_deg, ALTITUDES, atol=1e-3)
    np.testing.assert_array_equal(p.point_index[beam, col], np.arange(len(xyz)))


def test_a_given_geometry_is_used_as_is():
    xyz, beam, col = synthetic_scan()
    geometry = project_unorganized(xyz, rows=32, columns=COLUMNS).geometry
    other, beam2, col2 = synthetic_scan(seed=5)
    p = project_unorganized(other, geometry=geometry)
    assert p.geometry is geometry
    np.testing.assert_array_equal(p.point_index[beam2, col2], np.arange(len(other)))


def test_bad_input_raises_one_documented_error():
    with pytest.raises(LidarEnhError, match="shape"):
        project_unorganized(np.zeros((10, 2)))
    with pytest.raises(LidarEnhError, match="no valid point"):
        project_unorganized(np.zeros((10, 3)))
    xyz, beam, _ = synthetic_scan()
    with pytest.raises(LidarEnhError, match="ring"):
        project_unorganized(xyz, ring=beam[:-1])
