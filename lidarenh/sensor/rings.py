"""Which ring (laser) each point of an unorganized cloud came from, where the cloud says it:
its ring field (:func:`field_rings`) or its own order (:func:`order_rings`).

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
from lidarenh.sensor.elevation import nearest_ring, point_angles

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
        mended: pieces of a laser's turn merged into the laser they belong to (a revolution's
            wrap or a duplicated firing gave one ring too many in the order).
    """

    method: str
    rows: np.ndarray
    count: int
    altitude_deg: np.ndarray
    mended: int = 0


def ring_order(xyz: np.ndarray, valid: np.ndarray | None = None) -> RingOrder | None:
    """Rings from the point order (ring by ring, else firing by firing), or None.

    Args:
        xyz: (N, 3) points in the order the file holds them, metres.
        valid: (N,) bool returns; None = every finite point not at the origin.
    """
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    if valid is None:
        valid = np.isfinite(xyz).all(axis=1) & (np.abs(xyz).sum(axis=1) > 0)
    elevation, azimuth = point_angles(xyz)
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
    if not MIN_RINGS <= len(cuts) + 1 <= MAX_RINGS:
        return None
    piece = np.zeros(index.size, dtype=np.int64)
    piece[cuts] = 1
    piece = np.cumsum(piece)
    if np.median(np.bincount(piece)) < MIN_POINTS_PER_RING:
        return None
    piece, mended = _merge_stubs(piece, elevation[index])
    order = _ordered_rings(RING_BY_RING, index, piece, int(piece[-1]) + 1, elevation, len(valid))
    if order is not None:
        order.mended = mended
    return order


STUB_SHARE = 0.25  # a piece under this share of the median piece is not a laser's turn


def _merge_stubs(piece: np.ndarray, elevation: np.ndarray) -> tuple[np.ndarray, int]:
    """Pieces (consecutive numbers along the file) with each short one merged into the
    neighbour piece nearest its median elevation: the turn of a laser that runs past the
    scan's start azimuth (the revolution's wrap) is cut there, leaving a stub of a few
    points that would be a ring of its own. Returns the pieces renumbered and how many."""
    sizes = np.bincount(piece)
    stubs = np.flatnonzero(sizes < STUB_SHARE * np.median(sizes))
    if stubs.size == 0 or stubs.size >= len(sizes) // 2:
        return piece, 0
    starts = np.r_[0, np.flatnonzero(np.diff(piece)) + 1]
    median = np.array([np.median(g) for g in np.split(elevation, starts[1:])])
    whole = np.setdiff1d(np.arange(len(sizes)), stubs)
    half_gap = 0.5 * float(np.median(np.abs(np.diff(median[whole])))) if whole.size > 1 else 0
    into = np.arange(len(sizes))
    for s in stubs:
        near = [n for n in (s - 1, s + 1) if 0 <= n < len(sizes) and n not in stubs
                and abs(median[n] - median[s]) < half_gap]  # only a stub of that laser's
        if near:
            into[s] = min(near, key=lambda n: abs(median[n] - median[s]))
    # the merged pieces' labels, renumbered in file order
    label = np.unique(into, return_inverse=True)[1]
    return label[piece], int(np.sum(into != np.arange(len(sizes))))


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


def field_rings(scans: list[np.ndarray], rings: list[np.ndarray], valids: list[np.ndarray],
                rows: int | None) -> tuple[np.ndarray, list[np.ndarray]]:
    """The rings of scans with a ring field: (beam altitudes, the rings' median elevations
    descending; (N,) row of each scan's points, :func:`field_rows`).

    Args:
        scans: (N, 3) float64 points of each scan; rings: (N,) int64 their ring field;
            valids: (N,) bool their returns; rows: the beam count, None = the highest ring + 1.
    """
    elevations = [point_angles(p)[0] for p in scans]
    ring_all = np.concatenate([r[v] for r, v in zip(rings, valids, strict=True)])
    if ring_all.min() < 0:
        raise LidarEnhError(f"ring values must be >= 0, found {ring_all.min()}")
    beams = rows or int(ring_all.max()) + 1
    elevation = np.concatenate([e[v] for e, v in zip(elevations, valids, strict=True)])
    altitude = np.sort(ring_altitudes(elevation, ring_all, beams))[::-1]
    scan_rows = [field_rows(altitude, e, r, v)
                 for e, r, v in zip(elevations, rings, valids, strict=True)]
    return altitude, scan_rows


def field_rows(altitude, elevation, ring, valid) -> np.ndarray:
    """(N,) row of each point: its ring's beam, the one nearest the ring's median elevation."""
    rows = np.full(len(ring), -1, dtype=np.int64)
    if valid.any():
        ring_alt = ring_altitudes(elevation[valid], ring[valid], int(ring[valid].max()) + 1)
        rows[valid] = nearest_ring(altitude, ring_alt)[ring[valid]]
    return rows


def order_rings(scans: list[np.ndarray], valids: list[np.ndarray], rows: int | None,
                where: str) -> tuple[np.ndarray, list[np.ndarray], str] | None:
    """The rings of scans kept in a firing order: (beam altitudes, the rings' median
    elevations over the scans; (N,) row of each scan's points; the method), or None when
    no scan is.

    Raises:
        LidarEnhError: scans in different orders (or ring counts), or a count other than
            `rows` when it is given.
    """
    orders = [ring_order(p, v) for p, v in zip(scans, valids, strict=True)]
    found = [o for o in orders if o is not None]
    if not found:
        return None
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
