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


# Elevation rows: the scan's own tilt, as an elevation offset that varies with azimuth.
TILT_SECTORS = 32
TILT_ITERATIONS = 2
TILT_MIN_RANGE_M = 2.0  # nearer points are smeared by any offset of the cloud's origin
MIN_SECTOR_POINTS = 20  # fewer points in a sector: no range term fitted there


def elevation_rows(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N,) row of each point: the ring nearest its elevation after the scan's tilt is removed
    (:func:`scan_tilt_deg`); -1 for invalid points.

    Args:
        altitude_deg: (H,) ring elevations of the recording, degrees, descending.
        xyz: (N, 3) points, metres; valid: (N,) bool returns.
    """
    elevation, _ = elevation_azimuth(xyz)
    rows = np.full(len(elevation), -1, dtype=np.int64)
    delta = scan_tilt_deg(altitude_deg, xyz, valid)
    rows[valid] = nearest_beam(altitude_deg, elevation[valid] - delta[valid])
    return rows


def scan_tilt_deg(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N,) float64 elevation offset (deg) of each point from its ring, from the scan's motion.

    A scan taken while the sensor moves (hand-held, deskewed afterwards) has rings that are
    not cones about the cloud's origin: a turn tilts them, by up to a ring gap in some
    directions (the same ``a(azimuth)`` for every ring, to first order), and a shift of the
    origin moves near points more than far ones (``b(azimuth) / range``). Both are measured in
    `TILT_SECTORS` azimuth sectors: first the tilt alone, as the circular mean of the far
    points' offsets from their nearest ring (on the circle of one ring gap, so a point nearer
    the next ring pulls the right way), interpolated between sector centres and refined
    `TILT_ITERATIONS` times; then ``a + b / range`` per sector by least squares on what is
    left. A scan seen from one still origin gets ~0. Invalid points get 0.
    """
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    elevation, azimuth = elevation_azimuth(xyz)
    delta = np.zeros(len(elevation))
    index = np.flatnonzero(valid)
    if len(altitude) < 3 or index.size < 10 * TILT_SECTORS:
        return delta
    e, az = elevation[index], azimuth[index]
    gap = float(np.median(np.abs(np.diff(altitude))))
    ranges = np.linalg.norm(np.asarray(xyz, dtype=np.float64)[index], axis=1)
    sector = np.minimum(((az + np.pi) / (2 * np.pi) * TILT_SECTORS).astype(np.int64),
                        TILT_SECTORS - 1)
    far = ranges > TILT_MIN_RANGE_M
    centres = (np.arange(TILT_SECTORS) + 0.5) * 2 * np.pi / TILT_SECTORS - np.pi
    shift = np.zeros(index.size)
    for _ in range(TILT_ITERATIONS):
        corrected = e[far] - shift[far]
        offset = corrected - altitude[nearest_beam(altitude, corrected)]
        turn = np.exp(2j * np.pi * offset / gap)
        sums = (np.bincount(sector[far], weights=turn.real, minlength=TILT_SECTORS)
                + 1j * np.bincount(sector[far], weights=turn.imag, minlength=TILT_SECTORS))
        step = np.where(np.abs(sums) > 0, np.angle(sums) / (2 * np.pi) * gap, 0.0)
        shift += np.interp(az, centres, step, period=2 * np.pi)
    delta[index] = shift + _offset_by_inverse_range(altitude, e - shift, ranges, sector)
    return delta


def _offset_by_inverse_range(altitude, elevation, ranges, sector) -> np.ndarray:
    """(N,) ``a[s] + b[s] / range``: per-sector least-squares fit of the offsets from the
    nearest ring (points already levelled, so offsets are within half a gap)."""
    offset = elevation - altitude[nearest_beam(altitude, elevation)]
    x = 1.0 / np.maximum(ranges, 0.5)  # nearer than half a metre: treated as half a metre
    n = np.bincount(sector, minlength=TILT_SECTORS).astype(np.float64)
    sx, sy = (np.bincount(sector, w, TILT_SECTORS) for w in (x, offset))
    sxx, sxy = (np.bincount(sector, w, TILT_SECTORS) for w in (x * x, x * offset))
    det = n * sxx - sx * sx
    fit = (n >= MIN_SECTOR_POINTS) & (det > 1e-12 * np.maximum(n * sxx, 1e-300))
    b = np.where(fit, (n * sxy - sx * sy) / np.where(fit, det, 1.0), 0.0)
    a = np.where(fit, (sy - b * sx) / np.maximum(n, 1.0), 0.0)
    return a[sector] + b[sector] * x
