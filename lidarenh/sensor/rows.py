"""The row of each point of a scan under a recording's rings (step 3 of the projection's
recipe, :mod:`lidarenh.sensor.projection`).

A row is found the way the recording's rings were (``SensorGeometry.rows_from``): the beam
of the point's ring field (:func:`lidarenh.sensor.rings.field_rows`), its place in the file's
firing order (:func:`lidarenh.sensor.rings.ring_order`), or the elevation ring nearest its
elevation once the scan's own tilt is removed (:func:`elevation_rows`,
:mod:`lidarenh.sensor.tilt`). Rows are numbered as the recording's rings, 0 = the highest.
"""

from __future__ import annotations

import numpy as np

from lidarenh.errors import LidarEnhError, warn
from lidarenh.sensor import azimuth as azimuths
from lidarenh.sensor import kernels
from lidarenh.sensor.elevation import point_angles, slope_table
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.rings import ELEVATION, ORDER_METHODS, field_rows, ring_order
from lidarenh.sensor.tilt import tilt_tables


def point_rows(geometry: SensorGeometry, xyz: np.ndarray, valid: np.ndarray,
               ring: np.ndarray | None = None, where: str = "cloud") -> np.ndarray | None:
    """(N,) row of each point of a scan under `geometry`, or None for "nearest beam".

    The ring field wins; else a geometry whose rows come from the firing order needs this
    scan in the same order, with as many rings.

    Raises:
        LidarEnhError: a scan whose rings cannot be found the way the recording's were.
    """
    if ring is not None:
        elevation = point_angles(xyz)[0]
        return field_rows(geometry.beam_altitude_deg, elevation, ring, valid)
    if geometry.rows_from == ELEVATION:
        return elevation_rows(geometry.beam_altitude_deg, xyz, valid)
    if geometry.rows_from not in ORDER_METHODS:
        return None
    order = ring_order(xyz, valid)
    if order is None or order.method != geometry.rows_from or order.count != geometry.H:
        found = "no firing order" if order is None else f"{order.count} rings {order.method}"
        raise LidarEnhError(f"{where}: expected {geometry.H} rings in {geometry.rows_from} as "
                            f"the recording's other scans, found {found}")
    if order.mended:
        warn(f"{where}: {order.count + order.mended} rings in the firing order, mended to "
             f"{order.count} ({order.mended} short piece(s) of a laser's turn past the scan's "
             f"start merged into their laser)")
    return order.rows


def elevation_rows(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N,) row of each point: the ring nearest its elevation after the scan's tilt is removed
    (:func:`lidarenh.sensor.tilt.scan_tilt_deg`); -1 for invalid points.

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
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    azimuth = azimuths.exact(x, y)  # the fast path's atan2f (numpy's differs on AVX-512)
    tables = tilt_tables(altitude, slope, azimuth, ranges, tangents=True)
    rows = kernels.slope_rings(slope, azimuth, ranges, tables, *slope_table(altitude))
    return rows, azimuth, ranges
