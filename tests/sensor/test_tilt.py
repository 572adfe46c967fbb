"""Elevation rings of a tilted scan: the row of each point is its true ring once levelled."""

from __future__ import annotations

import numpy as np

from lidarenh.sensor.elevation import nearest_ring
from lidarenh.sensor.rows import elevation_rows, rows_of_points

RINGS = np.linspace(22.0, -22.0, 32)  # deg, 1.42 deg apart, top first


def ring_scan(tilt_deg: float, seed: int = 0):
    """A 32-ring scan (1024 points a ring) of walls 4-30 m away, rotated by `tilt_deg` about
    the x axis (a hand-held sensor rolled mid-scan): (N, 3) float32 points, (N,) true ring."""
    rng = np.random.default_rng(seed)
    ring = np.repeat(np.arange(len(RINGS)), 1024)
    azimuth = np.tile(np.linspace(-np.pi, np.pi, 1024, endpoint=False), len(RINGS))
    elevation = np.radians(RINGS[ring] + rng.normal(0, 0.03, ring.size))
    distance = rng.uniform(4, 30, ring.size)
    p = np.stack([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                  np.sin(elevation)], axis=-1) * distance[:, None]
    a = np.radians(tilt_deg)
    roll = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    return (p @ roll.T).astype(np.float32), ring


def test_a_level_scan_gets_its_rings():
    p, ring = ring_scan(0.0)
    rows, azimuth, ranges = rows_of_points(RINGS, p)
    assert np.array_equal(rows, ring)
    assert np.allclose(ranges, np.linalg.norm(p, axis=1), rtol=1e-6)
    assert np.allclose(azimuth, np.arctan2(p[:, 1], p[:, 0]))


def test_a_tilted_scan_gets_its_rings_where_plain_elevation_does_not():
    p, ring = ring_scan(1.2)  # most of a ring gap at azimuth +-90 deg
    elevation = np.degrees(np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1])))
    plain = nearest_ring(RINGS, elevation)
    assert np.mean(plain != ring) > 0.2  # the tilt moves a fifth of the points a ring off
    levelled = elevation_rows(RINGS, p, np.ones(len(p), bool))
    assert np.mean(levelled == ring) > 0.995


def test_points_straight_up_or_down_take_the_end_rings():
    p, _ = ring_scan(0.0)
    p = np.concatenate([p, np.float32([[0, 0, 5], [0, 0, -5]])])
    rows = rows_of_points(RINGS, p)[0]
    assert rows[-2] == 0 and rows[-1] == len(RINGS) - 1
