"""Approximate azimuths give the pixels of the exact ones (atan2f): lidarenh.sensor.azimuth."""

from __future__ import annotations

import numpy as np

from lidarenh.sensor import azimuth, pixel_kernels
from lidarenh.sensor.elevation import slope_table
from lidarenh.sensor.tilt import TILT_TABLE_BINS

RINGS = np.linspace(22.0, -22.0, 32)  # deg, top first


def random_points(n: int, seed: int = 0):
    """(n,) float32 x, y over every scale and direction, axes and signed zeros included."""
    rng = np.random.default_rng(seed)
    x = (rng.normal(size=n) * 10.0 ** rng.uniform(-4, 3, n)).astype(np.float32)
    y = (rng.normal(size=n) * 10.0 ** rng.uniform(-4, 3, n)).astype(np.float32)
    x[:8], y[:8] = [0, -0.0, 0, -0.0, 1, -1, 1, -1], [1, 1, -1, -1, 0, 0, -0.0, -0.0]
    x[8:12], y[8:12] = [3e38, -3e38, 1e-40, -2e-45], [2e38, 3e38, -3e-40, 1e-45]  # extremes
    return x, y


def test_the_approximation_is_within_a_few_steps_of_arctan2():
    x, y = random_points(1_000_000)
    exact = azimuth.exact(x, y)
    found = azimuth.approximate(x, y)
    steps = np.abs(found.astype(np.float64) - exact) / np.spacing(np.abs(exact))
    plain = ~((x == 0) | (y == 0) | (np.abs(x) > azimuth.BIG) | (np.abs(y) > azimuth.BIG))
    assert plain[10:].all() and not plain[:10].any()  # zeros and extremes are special
    assert steps[plain].max() <= 3 < azimuth.ULPS / 4
    assert np.isfinite(found).all()


def test_pixels_are_those_of_the_exact_azimuths():
    x, y = random_points(400_000, seed=1)
    rng = np.random.default_rng(2)
    with np.errstate(over="ignore"):  # the extreme points' hypot is inf on purpose
        z = (rng.uniform(-0.4, 0.4, x.size) * np.hypot(x, y)).astype(np.float32)
    z[:12] = 0.0
    slope, ranges = pixel_kernels._tangents(x, y, z)
    keep = (ranges > 0) & np.isfinite(slope)  # what returns give
    x, y, slope, ranges = x[keep], y[keep], slope[keep], ranges[keep]
    # a moving scan's tilt tables A..D (lidarenh.sensor.kernels.tilt)
    tilt = (rng.normal(0, 1, (4, TILT_TABLE_BINS)) * [[0.3], [0.1], [2.0], [0.5]])
    tilt = np.ascontiguousarray(tilt, dtype=np.float32)
    phase = np.radians(rng.uniform(-1, 1, len(RINGS))).astype(np.float32)
    w, stride = 2048, 2048 + pixel_kernels.ROW_PAD
    tables = (tilt, *slope_table(RINGS), phase, w, stride)
    found = azimuth.pixels(x, y, slope, ranges, *tables)
    exact = azimuth.ring_pixels(slope, azimuth.exact(x, y), ranges, x, y, *tables,
                                np.float32(0))[0]
    assert np.array_equal(found, exact)
    approximate = azimuth.ring_pixels(slope, azimuth.approximate(x, y), ranges, x, y,
                                      *tables, azimuth.ULPS)
    assert approximate[1][:10].all()  # zeros and extremes: the exact azimuth
    assert 0 < approximate[1].mean() < 0.05  # a few points need the exact azimuth
