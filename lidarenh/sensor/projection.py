"""The spherical projection of an unorganized cloud of any spinning lidar: the recipe.

A recording's ring model (a :class:`SensorGeometry` with zero stagger and identity
transforms) is fitted once, on scans spread over it (:func:`fit_geometry`):

1. the returns of each fit scan;
2. the rings, in this order of evidence: a ring field (:func:`rings.field_rings`); else the
   file's firing order, ring by ring or firing by firing (:func:`rings.order_rings`); else
   elevation rings (:mod:`ring_fit`):
   a. their count: given, or agreed over disjoint runs of the scans;
   b. their elevations: peaks of the elevation comb (:mod:`beams`) that recur over the scans
      once each scan is levelled by its tilt (:mod:`tilt`, :mod:`ring_search`);
   c. a check that they are rings: points near them;
3. the row of each fit point (:mod:`rows`): its ring's beam, its place in the firing order,
   or the ring nearest its elevation once the scan's tilt is removed;
4. the columns (:mod:`columns`): the width from the firings per turn, and a phase per ring
   (the ring's ``beam_azimuth_deg``) that puts its points mid-column.

Each scan is then projected under it (:func:`project_unorganized`): 1, the returns; 3, the
row of each point as the recording's were found (``SensorGeometry.rows_from``); 4, its
column, the azimuth's (``geometry.project``) unless the file order gives it (a cloud kept
firing by firing has its firings as columns, one kept ring by ring its successive points
on successive columns); 5, the images, pixel ``(r, c)`` holding the NEAREST of the points
that fall into it (``point_index[r, c]``, :mod:`layers`). Under a geometry of levelled
elevation rings the usual file (no ring field) takes 3-4 in one compiled pass over its
returns (:mod:`pixels`) and 5 from their pixels (:func:`layers.project_returns`).
6, how well each scan became an image (points kept, rows off their rings) is checked by
the reader of the recording (:mod:`lidarenh.io.clouds.quality`).

5 also keeps a second-return layer (``second_index``, :mod:`layers`): in each pixel, the nearest
of the points that fell into it after the first; the sampler takes both layers' points. With
a ring field, no-returns that a motion compensation moved off the origin are not returns (1,
:mod:`compensated`).

(Module names above are those of :mod:`lidarenh.sensor`.)
"""

from __future__ import annotations

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.columns import point_columns, recording_width, ring_phases_deg
from lidarenh.sensor.compensated import moved_no_returns
from lidarenh.sensor.elevation import point_angles
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.layers import Projection, nearest_layers
from lidarenh.sensor.ring_fit import check_rings, ring_count, ring_elevations
from lidarenh.sensor.rings import (
    ELEVATION,
    FIRING_BY_FIRING,
    RING_BY_RING,
    RING_FIELD,
    field_rings,
    order_rings,
)
from lidarenh.sensor.rows import elevation_rows, point_rows, rows_of_points


def fit_geometry(
    xyz: np.ndarray | list[np.ndarray],
    *,
    ring: np.ndarray | list[np.ndarray] | None = None,
    rows: int | None = None,
    columns: int | None = 1024,
    frequency_hz: float = 10.0,
    where: str = "cloud",
) -> SensorGeometry:
    """Spherical geometry whose rings are found in the points of one or more scans.

    Args:
        xyz: (N, 3) points of one scan in file order, or a list of such arrays (scans spread
            over a recording: a steadier fit, and elevation rings that persist across scans).
        ring: (N,) ring of each point (or a list, as `xyz`): each beam is then one ring's
            median elevation; without it rings come from the firing order, else elevations.
        rows: ring count for an elevation fit; None = the rings found. A firing order or ring
            field that disagrees with it is an error.
        columns: image width; None = from the firings per ring per revolution (median scan).
        frequency_hz: scan rate stored in the geometry.
        where: the recording, for messages.

    Raises:
        LidarEnhError: no valid point, scans whose firing orders disagree, or no rings found.
    """
    # 1. the returns of each fit scan
    scans = [np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in _listed(xyz)]
    valids = [np.isfinite(p).all(axis=1) & (np.abs(p).sum(axis=1) > 0) for p in scans]
    if not any(v.any() for v in valids):
        raise LidarEnhError(f"{where}: expected points to fit rings to, found no valid point")
    # 2. the rings and 3. the row of each point: a ring field, the firing order, else
    # elevation rings (count, elevations, check) and each point on its levelled ring
    if ring is not None:
        rings = [np.asarray(r).reshape(-1).astype(np.int64) for r in _listed(ring)]
        altitude, scan_rows = field_rings(scans, rings, valids, rows)
        rows_from = RING_FIELD
    elif (order := order_rings(scans, valids, rows, where)) is not None:
        altitude, scan_rows, rows_from = order
    else:
        altitude = _elevation_rings(scans, valids, rows, where)
        scan_rows = [elevation_rows(altitude, p, v) for p, v in zip(scans, valids, strict=True)]
        rows_from = ELEVATION
    # 4. the columns: the width from the firings per turn, each ring's phase
    azimuths = [point_angles(p[v])[1] for p, v in zip(scans, valids, strict=True)]
    picked = [r[v] for r, v in zip(scan_rows, valids, strict=True)]
    if columns is None:
        columns = recording_width(azimuths, picked, rows_from == RING_BY_RING)
    phase = ring_phases_deg(np.concatenate(azimuths), np.concatenate(picked), len(altitude),
                            columns)
    source = f"rows from the {rows_from}"
    if rows_from == FIRING_BY_FIRING:
        source += ", one column per firing"
    return spherical_geometry(altitude, columns, source, frequency_hz,
                              azimuth_deg=phase, rows_from=rows_from)


def _elevation_rings(scans, valids, rows, where) -> np.ndarray:
    """Step 2 for elevation rings (:mod:`lidarenh.sensor.ring_fit`): (H,) ring altitudes
    (deg, descending). Raises LidarEnhError when they are no rings."""
    points = [p[v] for p, v in zip(scans, valids, strict=True)]
    elevations = [point_angles(p)[0][v] for p, v in zip(scans, valids, strict=True)]
    ranges = [np.linalg.norm(p, axis=1)[v] for p, v in zip(scans, valids, strict=True)]
    count = rows if rows is not None else ring_count(elevations, ranges, points, where)  # a
    altitude = ring_elevations(elevations, ranges, points, count)  # b
    check_rings(altitude, scans, valids, rows is not None, where)  # c
    return altitude


def _listed(values) -> list:
    return list(values) if isinstance(values, list | tuple) else [values]


def spherical_geometry(altitude_deg: np.ndarray, columns: int, source: str,
                       frequency_hz: float = 10.0, model: str = "",
                       azimuth_deg: np.ndarray | None = None,
                       rows_from: str = "") -> SensorGeometry:
    """A :class:`SensorGeometry` with the given beams, zero stagger and identity transforms.

    Args:
        altitude_deg: (H,) beam elevations, degrees, top first.
        columns: image width W.
        source: where the geometry came from (for `lidarenh info`).
        azimuth_deg: (H,) per-ring azimuth phase, degrees; None = zeros.
        rows_from: how a point's row is found (:mod:`lidarenh.sensor.rings` method names).
    """
    h = len(altitude_deg)
    return SensorGeometry.from_beams(
        altitude_deg, azimuth_deg, columns, shift=np.zeros(h, dtype=np.int64),
        frequency_hz=frequency_hz, model=model or f"spinning lidar, {h} beams", source=source,
        rows_from=rows_from,
    )


def project_unorganized(
    xyz: np.ndarray,
    *,
    ring: np.ndarray | None = None,
    rows: int | None = None,
    columns: int | None = 1024,
    geometry: SensorGeometry | None = None,
    intensity: np.ndarray | None = None,
    min_range: float = 0.0,
    where: str = "cloud",
    returns: np.ndarray | None = None,
) -> Projection:
    """Project an unorganized cloud into a lidar image, keeping the nearest point per pixel.

    Args:
        xyz: (N, 3) points in the sensor frame, metres, in file order (the order can say the
            ring). Non-finite points and points at range <= `min_range` get no pixel.
        ring: (N,) beam number of each point, if the cloud has it (any numbering: rows are
            ordered by the rings' median elevation, top first).
        rows: number of beams for an elevation fit; None = the rings found.
        columns: image width; None = estimated from the points per ring.
        geometry: use this geometry instead of fitting one (e.g. the one of the recording,
            so every scan has the same rings); `rows` and `columns` are then ignored.
        intensity: (N,) per-point intensity -> ``Projection.signal``.
        min_range: metres; nearer points (ego-vehicle hits) are dropped.
        where: the file, for messages.
        returns: (N,) bool, which points are returns, when the caller has found them already
            (None: the finite points not at the origin).

    Returns:
        :class:`Projection`.
    """
    xyz = np.asarray(xyz)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise LidarEnhError(f"expected points of shape (N, 3), found {xyz.shape}")
    ring = _ring_field(ring, len(xyz))
    returns, valid = _returns(xyz, returns, min_range, ring)  # 1. the returns
    if geometry is None:  # 2-4. the rings and columns of this scan alone
        geometry = fit_geometry(xyz, ring=ring, rows=rows, columns=columns, where=where)
    if ring is None and plain_elevation(geometry):
        # 3-4 in one float32 pass: the angles found once serve rows, columns and ranges alike
        p32 = np.asarray(xyz, dtype=np.float32)
        if valid.size < len(p32):
            p32 = np.take(p32, valid, axis=0)
        beam, azimuth, rng = rows_of_points(geometry.beam_altitude_deg, p32)
        col = geometry.plain_columns(azimuth, beam)
    else:
        p64 = xyz.astype(np.float64)
        row_of = point_rows(geometry, p64, returns, ring, where)  # 3. the rows
        # 4. the columns: the azimuth's, or the file order's
        beam, col, rng = geometry.project(p64[valid],
                                          rows=None if row_of is None else row_of[valid])
        order_col = point_columns(geometry, p64, returns, row_of)
        if order_col is not None:
            col = order_col[valid]
    return nearest_layers(geometry, xyz, valid, beam, col, rng, intensity)  # 5. images


def _returns(xyz: np.ndarray, returns: np.ndarray | None, min_range: float,
             ring: np.ndarray | None = None):
    """((N,) bool returns, int64 indices of those beyond `min_range`) of (N, 3) points; with
    a ring field, no-returns a motion compensation moved off the origin are none
    (:mod:`lidarenh.sensor.compensated`).

    Raises LidarEnhError when none is beyond it."""
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    # isfinite(x + y + z) is one pass instead of three; a NaN or inf anywhere propagates
    if returns is None:
        returns = np.isfinite(x + y + z) & ((x != 0) | (y != 0) | (z != 0))
    if ring is not None:
        returns = returns & ~moved_no_returns(xyz, ring, returns)
    if min_range > 0:
        returns_beyond = returns & (np.linalg.norm(xyz, axis=1) > min_range)
    else:
        returns_beyond = returns
    valid = np.flatnonzero(returns_beyond)
    if valid.size == 0:
        raise LidarEnhError(f"cloud of {len(xyz)} points has no valid point beyond {min_range} m")
    return returns, valid


def _ring_field(ring: np.ndarray | None, n: int) -> np.ndarray | None:
    """The (N,) int64 ring field of a cloud of `n` points, or None. Raises LidarEnhError on
    a field of another length or with negative rings."""
    if ring is None:
        return None
    ring = np.asarray(ring).reshape(-1).astype(np.int64)
    if len(ring) != n or ring.min() < 0:
        raise LidarEnhError(f"ring has {len(ring)} entries (min {ring.min()}), expected {n} >= 0")
    return ring


def plain_elevation(geometry: SensorGeometry) -> bool:
    """True when a point's pixel follows from its levelled elevation ring and its azimuth
    alone (rows from elevation rings, a plain spherical geometry):
    :func:`lidarenh.sensor.layers.project_returns`."""
    return geometry.rows_from == ELEVATION and geometry._plain_spherical()
