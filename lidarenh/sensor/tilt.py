"""The tilt of a scan's elevation rings: how far each point's ring is off the recording's.

A scan taken while the sensor moves (hand-held, deskewed afterwards) has rings that are not
cones about the cloud's origin; :func:`scan_tilt_deg` measures the offset (by
:mod:`lidarenh.sensor.ring_search` where a first guess is not enough), and
:func:`tilt_tables` / :func:`return_tilt_tables` give it as tables over the azimuth, which
the rows (:mod:`lidarenh.sensor.rows`) and the pixels of the returns
(:mod:`lidarenh.sensor.pixels`) level each point's elevation by.
"""

from __future__ import annotations

import numpy as np

from lidarenh.sensor import kernels, ring_search
from lidarenh.sensor.elevation import RING_TABLE_STEP_DEG, point_angles, ring_table

# The scan's own tilt, as an elevation offset that varies with azimuth.
TILT_SECTORS = 32
TILT_ITERATIONS = 2
TILT_MIN_RANGE_M = 2.0  # nearer points are smeared by any offset of the cloud's origin
MIN_SECTOR_POINTS = 20  # fewer points in a sector: no range term fitted there
TILT_FIT_POINTS = 8000  # far points the fit uses (a statistic: more only costs time)
TILT_TABLE_BINS = 4096  # the tilt is applied from a table of this many azimuth bins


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
    tables = tilt_tables(altitude, elevation, azimuth, ranges)
    return kernels.tilt(azimuth, ranges, slope, tables)


def tilt_tables(altitude, elevation, azimuth, ranges, tangents: bool = False):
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


def return_tilt_tables(altitude_deg, x, y, slope, ranges):
    """:func:`tilt_tables` of the returns of a scan given as float32 x, y (m), elevation
    tangent and range (m), fitted on the far points of
    :func:`lidarenh.sensor.kernels.beyond_indices` at their exact azimuths."""
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    if not _fits(altitude, slope):
        return _no_tilt()
    pick = kernels.beyond_indices(ranges, TILT_MIN_RANGE_M, TILT_FIT_POINTS)
    return _fitted_tables(altitude, slope[pick], np.arctan2(y[pick], x[pick]), ranges[pick],
                          tangents=True)
