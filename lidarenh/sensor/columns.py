"""The columns of a lidar image of an unorganized cloud (step 4 of the projection's recipe,
:mod:`lidarenh.sensor.projection`).

For the recording: the image width, from the firings per turn of its scans
(:func:`recording_width`), and a phase per ring that puts the ring's points mid-column
(:func:`ring_phases_deg`). For a scan: the column of a point is its azimuth's
(:meth:`lidarenh.sensor.geometry.SensorGeometry.project`), except where the file's firing
order says more (:func:`point_columns`).
"""

from __future__ import annotations

import numpy as np

from lidarenh.sensor import pixel_kernels
from lidarenh.sensor import rings as ring_methods
from lidarenh.sensor.elevation import point_angles
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.rows import point_rows

COLUMN_STEP = 64  # image widths are multiples of this (crops and 2x models need even sizes)
MAX_COLUMNS = 16384  # no spinning lidar fires more often per turn (Ouster: 2048)


def recording_width(azimuths: list[np.ndarray], rows: list[np.ndarray],
                    every_firing: bool = False) -> int:
    """Image width of a recording: the median over its scans of :func:`estimate_columns`
    (a turning scan's deskewed steps are off), a multiple of `COLUMN_STEP`.

    Args:
        azimuths, rows: per scan, (N,) azimuth (rad) and row of its valid points.
    """
    widths = [estimate_columns(a, r, every_firing) for a, r in zip(azimuths, rows, strict=True)]
    return int(np.median(widths) // COLUMN_STEP * COLUMN_STEP)


def estimate_columns(azimuth_rad: np.ndarray, rows: np.ndarray, every_firing: bool = False) -> int:
    """Image width for a scan: the smallest multiple of 64 that holds its firings per turn.

    Firings per turn = 2 pi over the azimuth step, the step of a beam being the median gap
    between its sorted point azimuths (median over beams with at least 50 points); this
    holds for clouds cropped to an azimuth window, or with dropped returns, where counting
    points would not. Rounding UP (with 0.5% slack, so an exact 2048 stays 2048) gives every
    firing a column of its own: KITTI's HDL-64E ~2002 -> 2048, nuScenes' HDL-32E at 20 Hz
    1084 -> 1088, a Hesai XT32's 2000 -> 2048; the price is a few empty pixels per row.

    With `every_firing` the firings per turn are counted instead (median over beams): a
    beam's points plus the firings missing in its gaps over 1.5 steps. A median step misses
    firings that come off the beat: KITTI's HDL-64E fires every 7th time half a step after
    the last, 2140 times a turn where its median step says 2002 (-> 2176 columns).

    Args:
        azimuth_rad: (N,) azimuth of each point of ONE scan, radians.
        rows: (N,) beam of each point.
    """
    azimuth_rad, rows = np.asarray(azimuth_rad, dtype=np.float64), np.asarray(rows)
    order = np.lexsort((azimuth_rad, rows))
    az, beam = azimuth_rad[order], rows[order]
    gaps = np.diff(az)
    same = (beam[1:] == beam[:-1]) & (gaps > 0)
    steps, firings = [], []
    for b in np.unique(beam):
        g = gaps[same & (beam[1:] == b)]
        if g.size >= 50:
            steps.append(np.median(g))
            dropped = np.maximum(np.rint(g[g > 1.5 * steps[-1]] / steps[-1]) - 1, 0)
            firings.append(g.size + 1 + dropped.sum())
    if not steps:
        return 1024
    per_revolution = 2 * np.pi / float(np.median(steps))
    if every_firing:
        per_revolution = max(per_revolution, float(np.median(firings)))
    # capped: a damaged or random cloud has tiny azimuth gaps and would ask for a gigapixel image
    per_revolution = min(per_revolution, MAX_COLUMNS)
    return max(COLUMN_STEP, COLUMN_STEP * int(np.ceil(per_revolution * 0.995 / COLUMN_STEP)))


def ring_phases_deg(azimuth_rad: np.ndarray, rows: np.ndarray, beams: int,
                    columns: int) -> np.ndarray:
    """(beams,) per-ring azimuth phase, degrees, that puts each ring's points mid-column.

    A ring fires at fixed azimuths; when they sit near column edges, ``rint`` sends
    neighbours to one pixel. The phase is the circular mean of the fractional column of the
    ring's points (column ``(2 pi - azimuth) W / 2 pi``, as :meth:`SensorGeometry.project`
    with zero beam azimuth), given in the geometry's beam-azimuth sense, so the projected
    column ``col - phase * W / 360`` of each point lands near a whole number.

    Args:
        azimuth_rad: (N,) azimuth of each point, radians (counter-clockwise from +x).
        rows: (N,) row of each point; rows outside [0, beams) are ignored.
    """
    rows = np.asarray(rows).reshape(-1)
    keep = (rows >= 0) & (rows < beams)
    column = np.mod(-np.asarray(azimuth_rad, dtype=np.float64)[keep] * columns / (2 * np.pi),
                    columns)
    turn = np.exp(2j * np.pi * column)  # the fractional column on a circle
    sums = (np.bincount(rows[keep], weights=turn.real, minlength=beams)
            + 1j * np.bincount(rows[keep], weights=turn.imag, minlength=beams))
    fraction = np.where(np.abs(sums) > 0, np.angle(sums) / (2 * np.pi), 0.0)
    return fraction * 360.0 / columns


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
    azimuth = point_angles(xyz[far])[1]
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


def point_columns(geometry: SensorGeometry, xyz: np.ndarray, valid: np.ndarray,
                  rows: np.ndarray | None = None) -> np.ndarray | None:
    """(N,) float64 column of each point when the file order says more than the azimuth,
    else None. Firing by firing (nuScenes): firing k is column ``c0 + k``
    (:func:`firing_columns`), so each laser of a firing has a pixel of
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
