"""A point's elevation and azimuth, and the ring nearest an elevation: the two questions every
step of the spherical projection asks (:mod:`lidarenh.sensor.projection`).

:func:`point_angles` is the one place a point's elevation (and azimuth) is computed in numpy;
:func:`nearest_ring` the one place the nearest ring of an elevation is decided. The compiled
per-point loops (:mod:`lidarenh.sensor.kernels`, :mod:`lidarenh.sensor.azimuth`) look the ring
up in the tables of :func:`ring_table` and :func:`slope_table`, which are built by
:func:`nearest_ring`: they differ from it only for elevations within `RING_TABLE_STEP_DEG` of
the midpoint between two rings.
"""

from __future__ import annotations

import numpy as np

RING_TABLE_STEP_DEG = 0.002  # the lookup's resolution: rows differ from exact nearest only
# for points within a thousandth of a degree of the midpoint between two rings
STEEPEST_DEG = 85.0  # the slope table's end: points steeper than this take its last rows


def point_angles(xyz: np.ndarray, precision: type = np.float64) -> tuple[np.ndarray, np.ndarray]:
    """(N,) elevation (deg, above the xy plane) and azimuth (rad, counter-clockwise from +x)
    of (N, 3) points.

    Args:
        precision: ``np.float64`` (the ring and column fits): ``degrees(arctan2(z, hypot(x,
            y)))``; ``np.float32`` (a scan's tilt, on every point of every scan): the same in
            float32 arithmetic, the horizontal distance as ``sqrt(x * x + y * y)`` (numpy's
            SIMD arctan2 beats a compiled loop there).
    """
    if precision is np.float32:
        p = np.asarray(xyz, dtype=np.float32).reshape(-1, 3)
        x, y, z = (np.ascontiguousarray(p[:, axis]) for axis in range(3))
        elevation = np.arctan2(z, np.sqrt(x * x + y * y))
        elevation *= np.float32(180.0 / np.pi)
        return elevation, np.arctan2(y, x)
    p = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    horizontal = np.hypot(p[:, 0], p[:, 1])
    return np.degrees(np.arctan2(p[:, 2], horizontal)), np.arctan2(p[:, 1], p[:, 0])


def nearest_ring(altitude_deg: np.ndarray, elevation_deg: np.ndarray) -> np.ndarray:
    """(N,) int64 index of the ring (any order of `altitude_deg`) nearest each elevation; a
    tie goes to the lower ring. Any angle unit, the same for both."""
    altitude_deg = np.asarray(altitude_deg, dtype=np.float64)
    order = np.argsort(altitude_deg)
    sorted_alt = altitude_deg[order]
    if len(sorted_alt) == 1:
        return np.zeros(len(elevation_deg), dtype=np.int64)
    pos = np.clip(np.searchsorted(sorted_alt, elevation_deg), 1, len(sorted_alt) - 1)
    below, above = sorted_alt[pos - 1], sorted_alt[pos]
    pick = np.where(np.abs(elevation_deg - below) <= np.abs(above - elevation_deg), pos - 1, pos)
    return order[pick]


_RING_TABLES: dict[bytes, tuple[float, np.ndarray, float]] = {}


def ring_table(altitude_deg: np.ndarray) -> tuple[float, np.ndarray, float]:
    """(low, table, gap): the nearest ring of elevation ``low + (k + 0.5) *
    RING_TABLE_STEP_DEG`` is ``table[k]``, and the median ring gap (deg), for `altitude_deg`
    (built once per ring set)."""
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    key = altitude.tobytes()
    if key not in _RING_TABLES:
        if len(_RING_TABLES) > 64:
            _RING_TABLES.clear()
        low = float(altitude.min()) - 5.0
        centres = low + (np.arange(int((np.ptp(altitude) + 10.0) / RING_TABLE_STEP_DEG) + 1)
                         + 0.5) * RING_TABLE_STEP_DEG
        _RING_TABLES[key] = (low, nearest_ring(altitude, centres).astype(np.int64),
                             float(np.median(np.abs(np.diff(altitude)))))
    return _RING_TABLES[key]


_SLOPE_TABLES: dict[bytes, tuple[float, float, np.ndarray]] = {}


def slope_table(altitude_deg: np.ndarray) -> tuple[float, float, np.ndarray]:
    """(low, per, table): the nearest ring of the elevation whose tangent is
    ``low + (k + 0.5) / per`` is ``table[k]`` (int32), one entry every
    ``tan(RING_TABLE_STEP_DEG)``: at most that step in elevation anywhere (d tan e >= d e)."""
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    key = altitude.tobytes()
    if key not in _SLOPE_TABLES:
        if len(_SLOPE_TABLES) > 64:
            _SLOPE_TABLES.clear()
        bottom = max(float(altitude.min()) - 5.0, -STEEPEST_DEG)
        top = min(float(altitude.max()) + 5.0, STEEPEST_DEG)
        low, step = np.tan(np.radians(bottom)), np.radians(RING_TABLE_STEP_DEG)
        count = int((np.tan(np.radians(top)) - low) / step) + 1
        centres = np.degrees(np.arctan(low + (np.arange(count) + 0.5) * step))
        _SLOPE_TABLES[key] = (float(low), 1.0 / step,
                              nearest_ring(altitude, centres).astype(np.int32))
    return _SLOPE_TABLES[key]
