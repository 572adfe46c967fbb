"""Spherical projection of an unorganized cloud of any spinning lidar into a lidar image.

Rows are rings, found in this order of evidence (:mod:`lidarenh.sensor.rings`): a ring/laser
field; else the cloud's firing order (ring by ring or firing by firing); else elevation rings
fitted over scans spread across the recording (:mod:`lidarenh.sensor.ring_fit`), as
``SensorGeometry.rows_from`` says. Columns come from the azimuth, shifted per ring by a
fitted phase (the ring's ``beam_azimuth_deg``) that puts its points mid-column. Pixel
``(r, c)`` holds the NEAREST of the points that fall into it (``point_index[r, c]``).

The pixel of a point is ``geometry.project(point, rows=row)`` with ``row`` its ring
(:func:`point_rows`; for elevation rings, plain ``project(point)``), except where the file
order gives the columns (:func:`point_columns`): a cloud kept firing by firing has its
firings as columns, one kept ring by ring its successive points on successive columns.
The geometry has zero stagger and identity transforms.

A second-return layer (``second_index``, :mod:`lidarenh.sensor.layers`) keeps, in each pixel,
the nearest of the points that fell into it after the first; the sampler takes both layers'
points. With a ring field, no-returns that the compensation moved off the origin are not returns
(:mod:`lidarenh.sensor.compensated`)."""

from __future__ import annotations

import numpy as np

from lidarenh.errors import LidarEnhError, warn
from lidarenh.sensor import pixel_kernels
from lidarenh.sensor import rings as ring_methods
from lidarenh.sensor.beams import (
    estimate_columns,
    fit_beam_altitudes,
    nearest_beam,
    ring_phases_deg,
)
from lidarenh.sensor.compensated import moved_no_returns
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.layers import Projection, nearest_layers
from lidarenh.sensor.ring_fit import recording_rings
from lidarenh.sensor.rings import (
    ORDER_METHODS,
    elevation_azimuth,
    firing_columns,
    ring_altitudes,
    ring_order,
)
from lidarenh.sensor.tilt import elevation_rows, ring_sharpness, rows_of_points

# Points within a quarter gap of their ring: ~0.5 for random elevations, >= 0.75 on every
# real recording here (BALM's hand-held scans the lowest); below this there are no rings.
MIN_RING_SHARPNESS = 0.65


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
    scans = [np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in _listed(xyz)]
    valids = [np.isfinite(p).all(axis=1) & (np.abs(p).sum(axis=1) > 0) for p in scans]
    if not any(v.any() for v in valids):
        raise LidarEnhError(f"{where}: expected points to fit rings to, found no valid point")
    if ring is not None:
        rings = [np.asarray(r).reshape(-1).astype(np.int64) for r in _listed(ring)]
        altitude, scan_rows, rows_from = _rings_from_field(scans, rings, valids, rows)
    else:
        altitude, scan_rows, rows_from = _rings_from_order(scans, valids, rows, where)
        if altitude is None:
            altitude, scan_rows = _rings_from_elevation(scans, valids, rows, where)
            rows_from = ring_methods.ELEVATION
    azimuths = [elevation_azimuth(p[v])[1] for p, v in zip(scans, valids, strict=True)]
    picked = [r[v] for r, v in zip(scan_rows, valids, strict=True)]
    if columns is None:  # the median scan's (a turning one's deskewed steps are off)
        columns = int(np.median([estimate_columns(a, r, rows_from == ring_methods.RING_BY_RING)
                                 for a, r in zip(azimuths, picked, strict=True)]) // 64 * 64)
    phase = ring_phases_deg(np.concatenate(azimuths), np.concatenate(picked), len(altitude),
                            columns)
    source = f"rows from the {rows_from}"
    if rows_from == ring_methods.FIRING_BY_FIRING:
        source += ", one column per firing"
    return spherical_geometry(altitude, columns, source, frequency_hz,
                              azimuth_deg=phase, rows_from=rows_from)


def _listed(values) -> list:
    return list(values) if isinstance(values, list | tuple) else [values]


def _rings_from_field(scans, rings, valids, rows):
    """Beams = the rings' median elevations (descending); rows of each scan's points."""
    elevations = [elevation_azimuth(p)[0] for p in scans]
    ring_all = np.concatenate([r[v] for r, v in zip(rings, valids, strict=True)])
    if ring_all.min() < 0:
        raise LidarEnhError(f"ring values must be >= 0, found {ring_all.min()}")
    beams = rows or int(ring_all.max()) + 1
    elevation = np.concatenate([e[v] for e, v in zip(elevations, valids, strict=True)])
    altitude = np.sort(ring_altitudes(elevation, ring_all, beams))[::-1]
    scan_rows = [_ring_field_rows(altitude, e, r, v)
                 for e, r, v in zip(elevations, rings, valids, strict=True)]
    return altitude, scan_rows, ring_methods.RING_FIELD


def _rings_from_order(scans, valids, rows, where):
    """(altitude, rows per scan, method) from the firing order, or (None, None, None)."""
    orders = [ring_order(p, v) for p, v in zip(scans, valids, strict=True)]
    found = [o for o in orders if o is not None]
    if not found:
        return None, None, None
    kinds = {(o.method, o.count) for o in found}
    if len(found) != len(orders) or len(kinds) > 1:
        seen = ", ".join(f"{c} rings {m}" for m, c in sorted(kinds))
        raise LidarEnhError(
            f"{where}: expected every scan in one firing order, found {len(found)} of "
            f"{len(orders)} sampled scans in one ({seen})"
        )
    method, count = kinds.pop()
    if rows is not None and rows != count:
        raise LidarEnhError(f"{where}: expected {rows} rows as asked, found {count} rings "
                            f"in the {method}")
    altitude = np.median(np.stack([o.altitude_deg for o in found]), axis=0)
    return altitude, [o.rows for o in found], method


def _rings_from_elevation(scans, valids, rows, where):
    """Elevation rings over all scans: (altitude, rows per scan, levelled nearest ring).

    Raises:
        LidarEnhError: no comb of rings in the elevations (fewer than 2 or more than
            ``MAX_RINGS`` peaks, or points no nearer their rings than random ones).
    """
    elevations = [elevation_azimuth(p)[0] for p in scans]
    ranges = [np.linalg.norm(p, axis=1) for p in scans]
    if rows is not None and len(scans) == 1:
        pick = valids[0]
        altitude = fit_beam_altitudes(elevations[0][pick], rows, ranges_m=ranges[0][pick])
    else:  # rings that recur over the scans once each is levelled (ring_fit)
        altitude = recording_rings([e[v] for e, v in zip(elevations, valids, strict=True)],
                                   [r[v] for r, v in zip(ranges, valids, strict=True)],
                                   [p[v] for p, v in zip(scans, valids, strict=True)],
                                   rows, where)
    if not 1 <= len(altitude) <= ring_methods.MAX_RINGS:
        raise LidarEnhError(
            f"{where}: expected rings (a ring field, a firing order or a comb of elevations), "
            f"found {len(altitude)} elevation peaks that recur over the scans"
        )
    sharpness = float(np.median([ring_sharpness(altitude, p, v)
                                 for p, v in zip(scans, valids, strict=True)]))
    if rows is None and sharpness < MIN_RING_SHARPNESS:  # asked-for rows are the user's call
        raise LidarEnhError(
            f"{where}: expected rings (a ring field, a firing order or a comb of elevations), "
            f"found points scattered between {len(altitude)} elevation peaks "
            f"({100 * sharpness:.0f} % within a quarter gap of one, random points give 50 %)"
        )
    scan_rows = [elevation_rows(altitude, p, v) for p, v in zip(scans, valids, strict=True)]
    return altitude, scan_rows


def _ring_field_rows(altitude, elevation, ring, valid) -> np.ndarray:
    """(N,) row of each point: its ring's beam, the one nearest the ring's median elevation."""
    rows = np.full(len(ring), -1, dtype=np.int64)
    if valid.any():
        ring_alt = ring_altitudes(elevation[valid], ring[valid], int(ring[valid].max()) + 1)
        rows[valid] = nearest_beam(altitude, ring_alt)[ring[valid]]
    return rows


def point_rows(geometry: SensorGeometry, xyz: np.ndarray, valid: np.ndarray,
               ring: np.ndarray | None = None, where: str = "cloud") -> np.ndarray | None:
    """(N,) row of each point of a scan under `geometry`, or None for "nearest beam".

    The ring field wins; else a geometry whose rows come from the firing order needs this
    scan in the same order, with as many rings.

    Raises:
        LidarEnhError: a scan whose rings cannot be found the way the recording's were.
    """
    if ring is not None:
        elevation = elevation_azimuth(xyz)[0]
        return _ring_field_rows(geometry.beam_altitude_deg, elevation, ring, valid)
    if geometry.rows_from == ring_methods.ELEVATION:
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
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    # isfinite(x + y + z) is one pass instead of three; a NaN or inf anywhere propagates
    if returns is None:
        returns = np.isfinite(x + y + z) & ((x != 0) | (y != 0) | (z != 0))
    if ring is not None:
        ring = np.asarray(ring).reshape(-1).astype(np.int64)
        if len(ring) != len(xyz) or ring.min() < 0:
            raise LidarEnhError(
                f"ring has {len(ring)} entries (min {ring.min()}), expected {len(xyz)} >= 0"
            )
        returns = returns & ~moved_no_returns(xyz, ring, returns)
    if min_range > 0:
        returns_beyond = returns & (np.linalg.norm(xyz, axis=1) > min_range)
    else:
        returns_beyond = returns
    valid = np.flatnonzero(returns_beyond)
    if valid.size == 0:
        raise LidarEnhError(f"cloud of {len(xyz)} points has no valid point beyond {min_range} m")
    if geometry is None:
        geometry = fit_geometry(xyz, ring=ring, rows=rows, columns=columns, where=where)
    if ring is None and geometry.rows_from == ring_methods.ELEVATION \
            and geometry._plain_spherical():
        # one float32 pass: the angles found once serve rows, columns and ranges alike
        p32 = np.asarray(xyz, dtype=np.float32)
        if valid.size < len(p32):
            p32 = np.take(p32, valid, axis=0)
        beam, azimuth, rng = rows_of_points(geometry.beam_altitude_deg, p32)
        col = geometry.plain_columns(azimuth, beam)
        return nearest_layers(geometry, xyz, valid, beam, col, rng, intensity)
    p64 = xyz.astype(np.float64)
    row_of = point_rows(geometry, p64, returns, ring, where)
    beam, col, rng = geometry.project(p64[valid], rows=None if row_of is None else row_of[valid])
    order_col = point_columns(geometry, p64, returns, row_of)
    if order_col is not None:
        col = order_col[valid]
    return nearest_layers(geometry, xyz, valid, beam, col, rng, intensity)


def plain_elevation(geometry: SensorGeometry) -> bool:
    """True when a point's pixel follows from its levelled elevation ring and its azimuth
    alone (rows from elevation rings, a plain spherical geometry):
    :func:`lidarenh.sensor.layers.project_returns`."""
    return geometry.rows_from == ring_methods.ELEVATION and geometry._plain_spherical()


def point_columns(geometry: SensorGeometry, xyz: np.ndarray, valid: np.ndarray,
                  rows: np.ndarray | None = None) -> np.ndarray | None:
    """(N,) float64 column of each point when the file order says more than the azimuth,
    else None. Firing by firing (nuScenes): firing k is column ``c0 + k``
    (:func:`lidarenh.sensor.rings.firing_columns`), so each laser of a firing has a pixel of
    its own even for exact copies. Ring by ring (KITTI raw): the azimuth's column, successive
    points of a laser's turn on successive columns (:func:`pixel_kernels.sequence_columns`).

    Args:
        xyz: (N, 3) points in file order, metres; valid: (N,) bool returns.
        rows: (N,) the points' rows when known (ring by ring), else found again.
    """
    if geometry.rows_from == ring_methods.FIRING_BY_FIRING and len(xyz) % geometry.H == 0:
        return firing_columns(xyz, valid, geometry.H, geometry.W)
    if geometry.rows_from != ring_methods.RING_BY_RING:
        return None
    rows = point_rows(geometry, xyz, valid) if rows is None else rows
    index = np.flatnonzero(valid)
    _, col, _ = geometry.project(xyz[index], rows=rows[index])
    out = np.full(len(xyz), np.nan)
    out[index] = pixel_kernels.sequence_columns(rows[index], col, geometry.W)
    return out
