"""Elevation rings: the row of each point of a cloud without a ring field or a firing order.

A point's row is the ring nearest its elevation once the scan's own tilt is removed. A scan
taken while the sensor moves (hand-held, deskewed afterwards) has rings that are not cones
about the cloud's origin (:func:`scan_tilt_deg`, :mod:`lidarenh.sensor.ring_search`). Rows
are numbered as the recording's rings, 0 = the highest.
"""

from __future__ import annotations

import numpy as np

from lidarenh.sensor import azimuth as azimuths
from lidarenh.sensor import kernels, pixel_kernels, ring_search
from lidarenh.sensor.elevation import (
    RING_TABLE_STEP_DEG,
    nearest_ring,
    point_angles,
    ring_table,
    slope_table,
)

# The scan's own tilt, as an elevation offset that varies with azimuth.
TILT_SECTORS = 32
TILT_ITERATIONS = 2
TILT_MIN_RANGE_M = 2.0  # nearer points are smeared by any offset of the cloud's origin
MIN_SECTOR_POINTS = 20  # fewer points in a sector: no range term fitted there
TILT_FIT_POINTS = 8000  # far points the fit uses (a statistic: more only costs time)
TILT_TABLE_BINS = 4096  # the tilt is applied from a table of this many azimuth bins


def elevation_rows(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N,) row of each point: the ring nearest its elevation after the scan's tilt is removed
    (:func:`scan_tilt_deg`); -1 for invalid points.

    Args:
        altitude_deg: (H,) ring elevations of the recording, degrees, descending.
        xyz: (N, 3) points, metres; valid: (N,) bool returns.
    """
    rows = np.full(len(valid), -1, dtype=np.int64)
    index = np.flatnonzero(valid)
    rows[index] = rows_of_points(altitude_deg, np.asarray(xyz)[index].astype(np.float32))[0]
    return rows


def rows_of_points(altitude_deg: np.ndarray, p: np.ndarray):
    """Row, azimuth and range of valid points: the ring nearest each levelled elevation.

    Args:
        altitude_deg: (H,) ring elevations (deg), descending.
        p: (N, 3) float32 points (returns only), metres.

    Returns:
        (N,) int64 rows, (N,) float32 azimuth (rad, counter-clockwise from +x) and range (m).

    The ring is looked up by the elevation's tangent ``z / sqrt(x^2 + y^2)`` (one division,
    no arctangent per point), levelled by the scan's tilt ``d`` as ``tan(e - d) =
    (tan e - tan d) / (1 + tan e tan d)``; the tilt is fitted on far points' elevations.
    """
    x, y, slope, ranges = kernels.slopes(np.ascontiguousarray(p, dtype=np.float32))
    rows, azimuth = _rows(np.asarray(altitude_deg, dtype=np.float64), x, y, slope, ranges)
    return rows, azimuth, ranges


def pixels_of_returns(altitude_deg: np.ndarray, phase_rad: np.ndarray, w: int, stride: int,
                      x: np.ndarray, y: np.ndarray, slope: np.ndarray, ranges: np.ndarray):
    """(N,) int32 padded pixel ``row * stride + column`` of points: the row as
    :func:`rows_of_points`, the column of a plain spherical geometry of width `w` whose rings
    have the azimuth phases `phase_rad` ((H,) float32), as
    :meth:`lidarenh.sensor.geometry.SensorGeometry.plain_columns` rounded to the nearest.

    Args:
        x, y, slope, ranges: contiguous (N + 1,) float32 x, y (m), elevation tangent and
            range (m) whose last entry is not a point (the empty pixel's of
            :func:`lidarenh.sensor.pixel_kernels.split_returns`).
    """
    n = x.size - 1
    x, y, slope, ranges = x[:n], y[:n], slope[:n], ranges[:n]
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    if _fits(altitude, slope):  # the fit on exact azimuths
        pick = kernels.beyond_indices(ranges, TILT_MIN_RANGE_M, TILT_FIT_POINTS)
        tables = _fitted_tables(altitude, slope[pick], np.arctan2(y[pick], x[pick]),
                                ranges[pick], tangents=True)
    else:
        tables = _no_tilt()
    return azimuths.pixels(x, y, slope, ranges, tables, *slope_table(altitude), phase_rad, w,
                           stride)


def return_pixels(geometry, returns: tuple) -> np.ndarray:
    """(R,) int32 padded pixel ``row * (W + ROW_PAD) + column`` of each of the R returns
    (:func:`lidarenh.sensor.pixel_kernels.split_returns`) under a plain-elevation geometry
    (:func:`lidarenh.sensor.projection.plain_elevation`): :func:`pixels_of_returns` with the
    geometry's rings, azimuth phases and width, what
    :func:`lidarenh.sensor.projection.project_returns` fills its images by."""
    x, y, _, slope, rng, _, _ = returns
    w = geometry.W
    phase = np.deg2rad(geometry.beam_azimuth_deg).astype(np.float32)  # as plain_columns
    return pixels_of_returns(geometry.beam_altitude_deg, phase, w, w + pixel_kernels.ROW_PAD,
                             x, y, slope, rng)


def _rows(altitude, x, y, slope, ranges):
    """(N,) int64 rows and float32 azimuth of points by their tangents and ranges (N,)."""
    levelling = _levelling(altitude, x, y, slope, ranges)
    return kernels.slope_rings(slope, *levelling), levelling[0]


def _levelling(altitude, x, y, slope, ranges):
    """What the ring of a point needs besides its tangent: (azimuth, ranges, the scan's tilt
    tables, the slope table low, per and table), the arguments of :func:`kernels.slope_rings`
    after the tangent."""
    azimuth = azimuths.exact(x, y)  # the fast path's atan2f (numpy's differs on AVX-512)
    tables = _tilt_tables(altitude, slope, azimuth, ranges, tangents=True)
    return (azimuth, ranges, tables, *slope_table(altitude))


def scan_tilt_deg(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N,) float32 elevation offset (deg) of each point from its ring, from the scan's motion.

    A scan taken while the sensor moves (hand-held, deskewed afterwards) has rings that are
    not cones about the cloud's origin. A turn tilts them, by up to a ring gap in some
    directions. A shift of the origin moves near points more than far ones. Both vary along
    the sweep, and they jump at its seam. The offset is ``A + (B cos e + C sin e) / range +
    D sin e``, with A..D varying over the azimuth (:mod:`lidarenh.sensor.ring_search`).

    It is measured on up to `TILT_FIT_POINTS` far points, in `TILT_SECTORS` azimuth sectors:
    - First guess: the circular mean, per sector, of the offsets from the nearest ring (on
      the circle of one ring gap), interpolated between sector centres and refined
      `TILT_ITERATIONS` times, then ``a + b / range`` by least squares.
    - If that guess leaves the points off their rings, the ring pattern is searched and the
      whole offset is fitted (:func:`lidarenh.sensor.ring_search.fit`).

    A scan seen from one still origin gets ~0. Invalid points get 0.
    """
    delta = np.zeros(len(valid), dtype=np.float32)
    index = np.flatnonzero(valid)
    elevation, azimuth, ranges = _angles(xyz, index)
    delta[index] = _tilt(np.asarray(altitude_deg, dtype=np.float64), elevation, azimuth, ranges)
    return delta


def _angles(xyz: np.ndarray, index: np.ndarray):
    """float32 elevation (deg), azimuth (rad) and range (m) of the points `index`."""
    p = np.asarray(xyz)[index].astype(np.float32)
    elevation, azimuth = point_angles(p, np.float32)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return elevation, azimuth, np.sqrt(x * x + y * y + z * z)


def _tilt(altitude, elevation, azimuth, ranges) -> np.ndarray:
    """(N,) float32 offset of each point's ring (see :func:`scan_tilt_deg`)."""
    slope = np.tan(np.radians(elevation)).astype(np.float32)
    tables = _tilt_tables(altitude, elevation, azimuth, ranges)
    return kernels.tilt(azimuth, ranges, slope, tables)


def _tilt_tables(altitude, elevation, azimuth, ranges, tangents: bool = False):
    """The scan's tilt as (4, TILT_TABLE_BINS) float32 tables of A..D over azimuth (bin k from
    -pi + k 2 pi / bins, see :func:`kernels.tilt`); zeros when the scan or the ring set is
    too small to fit. `elevation` is in degrees, or tangents when `tangents`."""
    if not _fits(altitude, elevation):
        return _no_tilt()
    # every k-th far point, evenly through the file: all azimuths
    e, az, r = kernels.sample_beyond(elevation, azimuth, ranges, TILT_MIN_RANGE_M,
                                     TILT_FIT_POINTS)
    return _fitted_tables(altitude, e, az, r, tangents)


def _fits(altitude, elevation) -> bool:
    """Whether a scan's tilt is fitted: 3 rings or more, 10 points per sector or more."""
    return len(altitude) >= 3 and elevation.size >= 10 * TILT_SECTORS


def _no_tilt():
    """The tilt tables of a scan not fitted: zeros."""
    return np.zeros((ring_search.FEATURES, TILT_TABLE_BINS), dtype=np.float32)


def _fitted_tables(altitude, e, az, r, tangents: bool):
    """The tilt tables fitted on the far points' elevations `e` (degrees, or tangents when
    `tangents`), azimuths `az` (rad) and ranges `r` (m)."""
    e = np.degrees(np.arctan(e)) if tangents else e
    low, table, gap = ring_table(altitude)
    steps, a, b = kernels.fit_tilt(e, az, r, altitude, gap, low, 1.0 / RING_TABLE_STEP_DEG,
                                   table, TILT_SECTORS, TILT_ITERATIONS, MIN_SECTOR_POINTS)
    # the first guess (offsets modulo about a ring gap), then the search and the fit
    params = ring_search.fit(e, az, r, altitude, steps + a, b, low, 1.0 / RING_TABLE_STEP_DEG,
                             table)
    # by tables over azimuth: the tilt moves < 0.01 deg within a bin
    return ring_search.tables(params, TILT_TABLE_BINS)


def ring_sharpness(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> float:
    """Share of a scan's valid points within a quarter ring gap of their nearest ring, once
    levelled (:func:`lidarenh.sensor.tilt.scan_tilt_deg`): ~1 for rings, 0.5 for random."""
    elevation, _ = point_angles(xyz)
    if not valid.any():
        return 0.0
    levelled = elevation[valid] - scan_tilt_deg(altitude_deg, xyz, valid)[valid]
    offset = np.abs(levelled - altitude_deg[nearest_ring(altitude_deg, levelled)])
    # one ring (a 2D scanner): "a quarter gap" is taken as half a degree
    gap = float(np.median(np.abs(np.diff(altitude_deg)))) if len(altitude_deg) > 1 else 2.0
    return float(np.mean(offset < 0.25 * gap))
