"""Which ring (laser) each point of an unorganized cloud came from, from the cloud's own order.

Many unorganized clouds still keep the order the sensor measured them in, and the order says
the ring exactly where elevations cannot (points seen from a moving or offset origin):

* ring by ring (KITTI raw): each laser's points follow one another through a whole turn, all
  lasers starting at the scan's start azimuth; cutting the sequence where the azimuth, taken
  from that start, falls back by more than half a turn gives one piece per laser;
* firing by firing (Velodyne drivers, the nuScenes sweeps): blocks of L points, one per laser,
  the lasers in the same order in every block, so a point's ring is its place in its block.

Either is accepted only when the data show it: enough pieces or blocks, and the rings' median
elevations in strict order along the laser sequence. Ring numbers returned here are ROWS:
0 = the ring with the highest median elevation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor import kernels
from lidarenh.sensor.beams import nearest_beam

RING_BY_RING = "firing order, ring by ring"
FIRING_BY_FIRING = "firing order, firing by firing"
RING_FIELD = "ring field"
ELEVATION = "elevation rings fitted over the recording"
ORDER_METHODS = (RING_BY_RING, FIRING_BY_FIRING)

MIN_RINGS, MAX_RINGS = 8, 256
MIN_POINTS_PER_RING = 100  # fewer points a piece is not a laser's turn
FIRING_SIZES = (16, 32, 64, 128)
# share of a firing block's points within half a ring gap of their position's median
MIN_FIRING_AGREEMENT = 0.5


@dataclass
class RingOrder:
    """Rings of one cloud found from its point order.

    Attributes:
        method: ``RING_BY_RING`` or ``FIRING_BY_FIRING``.
        rows: (N,) int64 row of each point, 0 = top ring; -1 for invalid points.
        count: number of rings.
        altitude_deg: (count,) float64 median elevation of each row's points, descending.
    """

    method: str
    rows: np.ndarray
    count: int
    altitude_deg: np.ndarray


def elevation_azimuth(xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N,) float64 elevation (deg) and azimuth (rad, counter-clockwise from +x) of (N, 3)."""
    p = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    horizontal = np.hypot(p[:, 0], p[:, 1])
    return np.degrees(np.arctan2(p[:, 2], horizontal)), np.arctan2(p[:, 1], p[:, 0])


def ring_order(xyz: np.ndarray, valid: np.ndarray | None = None) -> RingOrder | None:
    """Rings from the point order (ring by ring, else firing by firing), or None.

    Args:
        xyz: (N, 3) points in the order the file holds them, metres.
        valid: (N,) bool returns; None = every finite point not at the origin.
    """
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    if valid is None:
        valid = np.isfinite(xyz).all(axis=1) & (np.abs(xyz).sum(axis=1) > 0)
    elevation, azimuth = elevation_azimuth(xyz)
    return (_ring_by_ring(elevation, azimuth, valid)
            or _firing_by_firing(elevation, valid))


def _ring_by_ring(elevation: np.ndarray, azimuth: np.ndarray, valid: np.ndarray):
    """Cut the valid points where the azimuth from the scan start falls back over half a turn."""
    index = np.flatnonzero(valid)
    if index.size < MIN_RINGS * MIN_POINTS_PER_RING:
        return None
    az = azimuth[index]
    steps = np.diff(az)
    # a clockwise sensor's turn runs the other way: measure the azimuth in its own sense
    if np.median(steps[np.abs(steps) < np.pi]) < 0:
        az = -az
    # the seam half a step before the first point: a ring's first point can sit exactly at
    # the scan's start azimuth, where rounding would put it on either side
    step = np.median(np.abs(steps[np.abs(steps) < np.pi])) if steps.size else 0.0
    from_start = np.mod(az - (az[0] - 0.5 * step), 2 * np.pi)
    cuts = np.flatnonzero(np.diff(from_start) < -np.pi) + 1
    count = len(cuts) + 1
    if not MIN_RINGS <= count <= MAX_RINGS:
        return None
    piece = np.zeros(index.size, dtype=np.int64)
    piece[cuts] = 1
    piece = np.cumsum(piece)
    sizes = np.bincount(piece, minlength=count)
    if np.median(sizes) < MIN_POINTS_PER_RING:
        return None
    return _ordered_rings(RING_BY_RING, index, piece, count, elevation, len(valid))


def _firing_by_firing(elevation: np.ndarray, valid: np.ndarray):
    """Blocks of L points, one per laser in a fixed order: the ring is the place in the block."""
    n = len(elevation)
    for size in FIRING_SIZES:
        if n % size or n < size * MIN_POINTS_PER_RING:
            continue
        blocks = np.where(valid, elevation, np.nan).reshape(-1, size)
        with np.errstate(all="ignore"):
            median = np.nanmedian(blocks, axis=0)
        if not np.isfinite(median).all():
            continue
        gaps = np.diff(median)
        if not (np.all(gaps > 0) or np.all(gaps < 0)):
            continue
        half_gap = 0.5 * np.min(np.abs(gaps))
        agree = np.abs(blocks - median) <= half_gap
        if np.mean(agree[np.isfinite(blocks)]) < MIN_FIRING_AGREEMENT:
            continue
        index = np.flatnonzero(valid)
        place = index % size
        return _ordered_rings(FIRING_BY_FIRING, index, place, size, elevation, n)
    return None


def _ordered_rings(method, index, laser, count, elevation, n) -> RingOrder | None:
    """Rows from laser numbers, top ring first, if the lasers' elevations are in strict order."""
    order = np.argsort(laser, kind="stable")
    starts = np.searchsorted(laser[order], np.arange(count))
    groups = np.split(elevation[index][order], starts[1:])
    if any(g.size == 0 for g in groups):
        return None
    median = np.array([np.median(g) for g in groups])
    gaps = np.diff(median)
    if np.all(gaps < 0):
        row_of_laser = np.arange(count)
    elif np.all(gaps > 0):
        row_of_laser = count - 1 - np.arange(count)
    else:
        return None
    rows = np.full(n, -1, dtype=np.int64)
    rows[index] = row_of_laser[laser]
    altitude = np.empty(count)
    altitude[row_of_laser] = median
    return RingOrder(method, rows, count, altitude)


# firing columns: the fit of column against firing uses points farther than this (near ones
# are the most displaced by the sweep's motion and the cloud's origin) and ignores residuals
# over this many columns (points far off their firing's azimuth)
FIRING_FIT_MIN_M = 5.0
FIRING_FIT_WINDOW = 30.0


def firing_columns(xyz: np.ndarray, valid: np.ndarray, size: int, w: int) -> np.ndarray:
    """(N,) float64 column (whole numbers in [0, w)) of each point of a cloud kept firing by
    firing: ``rint(c0 + s k)`` for the point's firing k = index // `size`.

    ``s`` (columns per firing, at least 1 in size, its sign the sense of turning) and ``c0``
    are fitted to the azimuth columns of the points farther than `FIRING_FIT_MIN_M`: a
    circular mean for ``c0``, then least squares on the residuals under `FIRING_FIT_WINDOW`
    columns, three times. Firings are thus on distinct columns (up to w firings a scan).

    Args:
        xyz: (N, 3) points in file order, metres; valid: (N,) bool returns.
        size: lasers per firing; w: image width.
    """
    firing = np.arange(len(xyz)) // size
    far = np.flatnonzero(valid & (np.hypot(xyz[:, 0], xyz[:, 1]) > FIRING_FIT_MIN_M))
    if far.size < 2:
        far = np.flatnonzero(valid)
    azimuth = np.arctan2(xyz[far, 1], xyz[far, 0])
    column = np.mod(-azimuth * w / (2 * np.pi), w)
    k = firing[far].astype(np.float64)
    # columns per firing: +-1 to start with (azimuth falling: columns climb with firings)
    slope = 1.0 if np.median(np.diff(np.unwrap(azimuth))) <= 0 else -1.0
    for _ in range(3):
        turn = np.exp(2j * np.pi * (column - slope * k) / w)
        start = np.angle(turn.sum()) / (2 * np.pi) * w
        residual = np.mod(column - start - slope * k + w / 2, w) - w / 2
        near = np.abs(residual) < FIRING_FIT_WINDOW
        if near.sum() > 10 and np.ptp(k[near]) > 0:
            slope += np.polyfit(k[near], residual[near], 1)[0]
    # at least a column a firing, so that no two firings share one
    slope = np.copysign(max(abs(slope), 1.0), slope)
    return np.mod(np.rint(start + slope * firing), w)


# Elevation rows: the scan's own tilt, as an elevation offset that varies with azimuth.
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
    rows[index] = rows_from_angles(altitude_deg, *_angles(xyz, index))
    return rows


def rows_from_angles(altitude_deg: np.ndarray, elevation_deg: np.ndarray,
                     azimuth_rad: np.ndarray, ranges_m: np.ndarray) -> np.ndarray:
    """(N,) int64 row of each valid point of a scan from its float32 angles and range (as
    :func:`point_angles` gives them): the ring nearest its levelled elevation."""
    delta = _tilt(np.asarray(altitude_deg, dtype=np.float64), elevation_deg, azimuth_rad,
                  ranges_m)
    return nearest_ring(altitude_deg, elevation_deg, delta)


def scan_tilt_deg(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N,) float32 elevation offset (deg) of each point from its ring, from the scan's motion.

    A scan taken while the sensor moves (hand-held, deskewed afterwards) has rings that are
    not cones about the cloud's origin: a turn tilts them, by up to a ring gap in some
    directions (the same ``a(azimuth)`` for every ring, to first order), and a shift of the
    origin moves near points more than far ones (``b(azimuth) / range``). Both are measured in
    `TILT_SECTORS` azimuth sectors on up to `TILT_FIT_POINTS` far points: first the tilt
    alone, as the circular mean of the offsets from the nearest ring (on the circle of one
    ring gap, so a point nearer the next ring pulls the right way), interpolated between
    sector centres and refined `TILT_ITERATIONS` times; then ``a + b / range`` per sector by
    least squares on what is left. A scan seen from one still origin gets ~0. Invalid points
    get 0.
    """
    delta = np.zeros(len(valid), dtype=np.float32)
    index = np.flatnonzero(valid)
    elevation, azimuth, ranges = _angles(xyz, index)
    delta[index] = _tilt(np.asarray(altitude_deg, dtype=np.float64), elevation, azimuth, ranges)
    return delta


def _angles(xyz: np.ndarray, index: np.ndarray):
    """float32 elevation (deg), azimuth (rad) and range (m) of the points `index`."""
    return point_angles(np.asarray(xyz)[index].astype(np.float32))


def point_angles(p: np.ndarray):
    """(N,) float32 elevation (deg), azimuth (rad) and range (m) of (N, 3) float32 points."""
    x, y, z = (np.ascontiguousarray(p[:, axis]) for axis in range(3))
    squared = x * x + y * y
    horizontal = np.sqrt(squared)
    elevation = np.arctan2(z, horizontal)  # numpy's SIMD arctan2 beats a compiled loop
    elevation *= np.float32(180.0 / np.pi)
    squared += z * z
    return elevation, np.arctan2(y, x), np.sqrt(squared)


def _tilt(altitude, elevation, azimuth, ranges) -> np.ndarray:
    """(N,) float32 offset of each point's ring (see :func:`scan_tilt_deg`)."""
    if len(altitude) < 3 or elevation.size < 10 * TILT_SECTORS:
        return np.zeros(elevation.size, dtype=np.float32)
    gap = float(np.median(np.abs(np.diff(altitude))))
    far = np.flatnonzero(ranges > TILT_MIN_RANGE_M)
    fit = far[:: max(1, far.size // TILT_FIT_POINTS)]  # evenly through the file: all azimuths
    low, table = _ring_table(altitude)
    steps, a, b = kernels.fit_tilt(elevation[fit], azimuth[fit], ranges[fit], altitude, gap,
                                   low, 1.0 / RING_TABLE_STEP_DEG, table, TILT_SECTORS,
                                   TILT_ITERATIONS, MIN_SECTOR_POINTS)
    # a + b / range by a table over azimuth: the tilt moves < 0.01 deg within a bin
    bin_sector, bin_between = _TABLE_BINS
    offset = (_on_circle(steps, *bin_between) + a[bin_sector]).astype(np.float32)
    return kernels.tilt(azimuth, ranges, offset, b[bin_sector].astype(np.float32))


def _between_centres(place: np.ndarray):
    """The two sector centres either side of each place and the weight of the second."""
    t = place - np.float32(0.5)
    below = np.floor(t)
    weight = t - below
    first = below.astype(np.int64) % TILT_SECTORS
    return first, (first + 1) % TILT_SECTORS, weight


def _table_bins():
    """Sector and sector-centre interpolation of each tilt-table bin's centre (constant)."""
    centre = (np.arange(TILT_TABLE_BINS, dtype=np.float32) + np.float32(0.5)) * np.float32(
        TILT_SECTORS / TILT_TABLE_BINS)
    return np.minimum(centre.astype(np.int64), TILT_SECTORS - 1), _between_centres(centre)


_TABLE_BINS = _table_bins()


def _on_circle(values, first, second, weight) -> np.ndarray:
    """Linear interpolation between sector-centre `values`, periodic in azimuth."""
    return values[first] + (values[second] - values[first]) * weight


_RING_TABLES: dict[bytes, tuple[float, np.ndarray]] = {}
RING_TABLE_STEP_DEG = 0.002  # the lookup's resolution: rows differ from exact nearest only
# for points within a thousandth of a degree of the midpoint between two rings


def nearest_ring(altitude_deg: np.ndarray, elevation_deg: np.ndarray,
                 delta: np.ndarray | None = None) -> np.ndarray:
    """(N,) int64 index of the ring nearest each elevation (minus `delta`, deg, when given:
    a scan's tilt), by a lookup table.

    :func:`lidarenh.sensor.beams.nearest_beam` by binary search costs more than the rest of
    a scan's rows; a table of the nearest ring every `RING_TABLE_STEP_DEG` (built once per
    ring set) answers in one gather.
    """
    low, table = _ring_table(altitude_deg)
    elevation = np.asarray(elevation_deg)
    if delta is None:
        delta = np.zeros(elevation.shape, dtype=elevation.dtype)
    return kernels.ring_lookup(elevation.reshape(-1), np.asarray(delta).reshape(-1),
                               low, 1.0 / RING_TABLE_STEP_DEG, table).reshape(elevation.shape)


def _ring_table(altitude_deg: np.ndarray) -> tuple[float, np.ndarray]:
    """(low, table): the nearest ring of elevation ``low + (k + 0.5) * RING_TABLE_STEP_DEG``
    is ``table[k]``, for `altitude_deg` (built once per ring set)."""
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    key = altitude.tobytes()
    if key not in _RING_TABLES:
        if len(_RING_TABLES) > 64:
            _RING_TABLES.clear()
        low = float(altitude.min()) - 5.0
        centres = low + (np.arange(int((np.ptp(altitude) + 10.0) / RING_TABLE_STEP_DEG) + 1)
                         + 0.5) * RING_TABLE_STEP_DEG
        _RING_TABLES[key] = (low, nearest_beam(altitude, centres).astype(np.int64))
    return _RING_TABLES[key]


def ring_sharpness(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> float:
    """Share of a scan's valid points within a quarter ring gap of their nearest ring, once
    levelled (:func:`lidarenh.sensor.rings.scan_tilt_deg`): ~1 for rings, 0.5 for random."""
    elevation, _ = elevation_azimuth(xyz)
    if not valid.any():
        return 0.0
    levelled = elevation[valid] - scan_tilt_deg(altitude_deg, xyz, valid)[valid]
    offset = np.abs(levelled - altitude_deg[nearest_ring(altitude_deg, levelled)])
    # one ring (a 2D scanner): "a quarter gap" is taken as half a degree
    gap = float(np.median(np.abs(np.diff(altitude_deg)))) if len(altitude_deg) > 1 else 2.0
    return float(np.mean(offset < 0.25 * gap))


def ring_altitudes(elevation: np.ndarray, ring: np.ndarray, h: int) -> np.ndarray:
    """(h,) median elevation (deg) of each ring's points; rings without points interpolated."""
    if ring.max() >= h:
        raise LidarEnhError(f"ring values reach {ring.max()} but the sensor has {h} beams")
    order = np.argsort(ring, kind="stable")
    rings, starts = np.unique(ring[order], return_index=True)
    groups = np.split(elevation[order], starts[1:])
    altitude = np.full(h, np.nan)
    altitude[rings] = [np.median(g) for g in groups]
    if len(rings) == 1:
        # One ring only: any spacing will do; 1 deg keeps rows distinct.
        return altitude[rings[0]] + rings[0] - np.arange(h, dtype=np.float64)
    return np.interp(np.arange(h), rings, altitude[rings])
