"""Recover an Ouster-style geometry from organized clouds that come without metadata.

Older drivers (ouster_example 2.x, as in the TIERS datasets) publish the cloud STAGGERED: point
(r, m) is beam r at measurement column m, so its azimuth is ``theta_e(m) - beam_azimuth[r]``
with ``theta_e(m) = 2*pi * (1 - m / W)`` (see :mod:`lidarenh.sensor.geometry`). Each beam's
azimuth offset, and so the per-row destagger shift, can therefore be read off the points
themselves; so can each beam's altitude. When the driver also published a destaggered range
image, the shift can instead be found exactly by aligning the cloud's `range` field with it.

Every function here is vectorised over the whole (H, W) cloud.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class BeamFit:
    """Beam angles fitted from one organized scan.

    Attributes:
        beam_altitude_deg: (H,) elevation of each beam, degrees.
        beam_azimuth_deg: (H,) azimuth offset of each beam, degrees (Ouster sign: the beam
            points at ``theta_e - azimuth``).
        residual_columns: robust spread (1.4826 x MAD) of the points' azimuth about their
            beam's fit, in columns; well below 1 when the columns really are measurement
            columns, tens to hundreds when they are not.
        points_used: number of points the fit used.
        points_per_beam: (H,) int64 points each beam's fit used (0 for a beam that saw
            nothing, e.g. the up-looking beams of an OS0 indoors).
    """

    beam_altitude_deg: np.ndarray
    beam_azimuth_deg: np.ndarray
    residual_columns: float
    points_used: int
    points_per_beam: np.ndarray


def encoder_angles(measurement_columns: np.ndarray, columns: int) -> np.ndarray:
    """Encoder angle (rad) of measurement column(s) m: ``2*pi * (1 - m / W)``."""
    return 2.0 * np.pi * (1.0 - np.asarray(measurement_columns, dtype=np.float64) / columns)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def _row_median(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(H,) median of each row's valid values (0 for a row without any); one sort, no loop."""
    ordered = np.sort(np.where(valid, values, np.inf), axis=1)  # invalid ones sort last
    n = valid.sum(axis=1)
    rows = np.arange(len(ordered))
    lo, hi = np.maximum((n - 1) // 2, 0), np.maximum(n // 2, 0)
    with np.errstate(invalid="ignore"):
        median = 0.5 * (ordered[rows, lo] + ordered[rows, hi])
    return np.where(n > 0, median, 0.0)


def _row_circular_median(angle: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(H,) median of each row's valid angles, taken around the row's circular mean."""
    unit = np.where(valid, np.exp(1j * angle), 0)
    centre = np.angle(unit.sum(axis=1))
    return centre + _row_median(_wrap(angle - centre[:, None]), valid)


def fit_beam_angles(
    xyz: np.ndarray,
    valid: np.ndarray,
    measurement_columns: np.ndarray,
    *,
    beam_to_lidar: np.ndarray | None = None,
    lidar_to_sensor: np.ndarray | None = None,
    min_range_m: float = 1.0,
    columns: int | None = None,
) -> BeamFit:
    """Fit each beam's altitude and azimuth offset from an organized scan.

    Args:
        xyz: (H, W, 3) points, metres, in the frame `lidar_to_sensor` maps to.
        valid: (H, W) bool, True where the point is a return.
        measurement_columns: (H, W) int, the measurement column each point was fired at
            (``arange(W)`` broadcast for a staggered cloud).
        beam_to_lidar: (4, 4) metres, beam origin (x radius, z height); default none.
        lidar_to_sensor: (4, 4) metres; default identity (points in the lidar frame).
        min_range_m: points closer than this are ignored (their angles are least precise).
        columns: measurement columns per revolution; default the cloud's width (give it when
            passing a subset of the columns).

    Returns:
        :class:`BeamFit`; rows without any usable point get 0 degrees.
    """
    h, n = valid.shape
    w = columns or n
    pts = np.asarray(xyz, dtype=np.float64).reshape(h, n, 3)
    l2s = np.eye(4) if lidar_to_sensor is None else np.asarray(lidar_to_sensor, dtype=np.float64)
    b2l = np.eye(4) if beam_to_lidar is None else np.asarray(beam_to_lidar, dtype=np.float64)
    lidar = (pts - l2s[:3, 3]) @ l2s[:3, :3]  # R^T (p - t): back to the lidar frame
    theta_e = encoder_angles(measurement_columns, w)
    bx, bz = b2l[0, 3], b2l[2, 3]
    # Beams start on a circle of radius bx at height bz; angles are those of (point - origin).
    origin = np.stack([bx * np.cos(theta_e), bx * np.sin(theta_e), np.full_like(theta_e, bz)], -1)
    v = lidar - origin
    horizontal = np.hypot(v[..., 0], v[..., 1])
    use = valid & (np.hypot(horizontal, v[..., 2]) >= min_range_m)
    elevation = np.arctan2(v[..., 2], horizontal)
    offset = _wrap(theta_e - np.arctan2(v[..., 1], v[..., 0]))
    altitude = _row_median(elevation, use)
    azimuth = _row_circular_median(offset, use)
    residual = _wrap(offset - azimuth[:, None])[use]
    mad = float(np.median(np.abs(residual))) if residual.size else float("inf")
    return BeamFit(
        beam_altitude_deg=np.rad2deg(altitude),
        beam_azimuth_deg=np.rad2deg(_wrap(azimuth)),
        residual_columns=1.4826 * mad * w / (2.0 * np.pi),
        points_used=int(use.sum()),
        points_per_beam=use.sum(axis=1).astype(np.int64),
    )


def fit_height_offset(
    xyz: np.ndarray,
    valid: np.ndarray,
    measurement_columns: np.ndarray,
    *,
    beam_to_lidar: np.ndarray,
    lidar_to_sensor: np.ndarray,
    range_window_m: tuple[float, float] = (1.0, 60.0),
) -> float:
    """Metres to add to the lidar-to-sensor height so each beam's elevation fits all ranges.

    With the right height, a beam's points satisfy ``v_z = tan(altitude) * v_h`` (v = point
    minus beam origin, h = horizontal distance); a height error d adds d to every v_z, which
    shows as a common intercept of the per-beam lines. One joint least-squares fit of the
    per-beam slopes and the shared intercept gives d. Indoors (ranges of a few metres) a 2 mm
    error in the nominal height tilts the fitted altitudes by ~0.06 deg, 25 cm at 200 m.
    """
    h, n = valid.shape
    pts = np.asarray(xyz, dtype=np.float64).reshape(h, n, 3)
    rot, t = lidar_to_sensor[:3, :3], lidar_to_sensor[:3, 3]
    lidar = (pts - t) @ rot
    theta_e = encoder_angles(measurement_columns, n)
    bx, bz = beam_to_lidar[0, 3], beam_to_lidar[2, 3]
    vx = lidar[..., 0] - bx * np.cos(theta_e)
    vy = lidar[..., 1] - bx * np.sin(theta_e)
    vz = lidar[..., 2] - bz
    hd = np.hypot(vx, vy)
    dist = np.hypot(hd, vz)
    use = valid & (dist >= range_window_m[0]) & (dist <= range_window_m[1])
    rows = np.broadcast_to(np.arange(h)[:, None], (h, n))[use]
    hd, vz = hd[use], vz[use]
    if hd.size < 100:
        return 0.0
    s_h = np.bincount(rows, hd, minlength=h)
    s_hh = np.bincount(rows, hd * hd, minlength=h)
    s_hz = np.bincount(rows, hd * vz, minlength=h)
    ok = s_hh > 0
    slope0 = np.where(ok, s_hz / np.where(ok, s_hh, 1.0), 0.0)[rows]  # per-beam slope at d=0
    shrink = np.where(ok, s_h / np.where(ok, s_hh, 1.0), 0.0)[rows]
    u = vz - hd * slope0  # residual without an intercept
    w = 1.0 - hd * shrink  # how the residual moves with the intercept
    denom = float(np.dot(w, w))
    return float(np.dot(u, w) / denom) if denom > 0 else 0.0


def fill_unseen_beams(fit: BeamFit, min_points: int = 1, period: int = 4) -> list[int]:
    """Give beams with fewer than `min_points` points angles from the beams that saw enough.

    Every return lies on its beam's ray, so even one point fits a beam better than any copy
    from its neighbours (a copied azimuth is ~0.3 deg off on the OS0 of the lab bag): by
    default only beams that saw nothing at all are filled.

    Altitudes are interpolated linearly in the beam number (extrapolated from the nearest
    eight fitted beams at either end); azimuths are copied from the nearest fitted beam with
    the same number modulo `period` (Ouster's offsets repeat every 4 beams), else the nearest.
    Changes `fit` in place and returns the filled beam numbers.
    """
    seen = np.flatnonzero(fit.points_per_beam >= min_points)
    missing = np.flatnonzero(fit.points_per_beam < min_points)
    if missing.size == 0 or seen.size < 2:
        return []
    alt = fit.beam_altitude_deg
    filled = np.interp(missing, seen, alt[seen])
    for end, near in ((missing < seen[0], seen[:8]), (missing > seen[-1], seen[-8:])):
        if end.any():
            slope, offset = np.polyfit(near, alt[near], 1)
            filled[end] = slope * missing[end] + offset
    alt[missing] = filled
    for row in missing:
        same = seen[seen % period == row % period]
        pool = same if same.size else seen
        fit.beam_azimuth_deg[row] = fit.beam_azimuth_deg[pool[np.argmin(np.abs(pool - row))]]
    return missing.tolist()


def shift_from_azimuths(beam_azimuth_deg: np.ndarray, columns: int) -> np.ndarray:
    """(H,) int64 destagger shift that lines the beams up: ``round((az - min az) * W / 360)``.

    Destaggered pixel (r, c) looks along ``theta_e(c) + 2*pi * shift[r] / W - az[r]``, the same
    for every row when ``shift[r] = az[r] * W / 360 + const``. The constant is a choice of the
    firmware; the smallest shift is 0 here, as ouster_example 2.x / firmware 2.x wrote it (the
    OS1-128 of the city bag: 24, 16, 8, 0 for +4.2, +1.4, -1.4, -4.2 degrees).
    """
    az = np.deg2rad(np.asarray(beam_azimuth_deg, dtype=np.float64))
    # Relative to the circular mean, so azimuths fitted in a frame turned by 180 deg work too.
    rel = np.rad2deg(_wrap(az - np.angle(np.exp(1j * az).sum())))
    return np.round((rel - rel.min()) * columns / 360.0).astype(np.int64)


def estimate_pixel_shift(
    xyz: np.ndarray,
    valid: np.ndarray,
    *,
    beam_to_lidar: np.ndarray | None = None,
    lidar_to_sensor: np.ndarray | None = None,
) -> np.ndarray:
    """(H,) int64 per-row destagger shift of a STAGGERED organized cloud, from point azimuths.

    Args:
        xyz: (H, W, 3) staggered points (column = measurement column), metres.
        valid: (H, W) bool returns.
        beam_to_lidar, lidar_to_sensor: as in :func:`fit_beam_angles`; they hardly matter for
            the shift (far points dominate) but make the fitted azimuths exact.
    """
    h, w = valid.shape
    columns = np.broadcast_to(np.arange(w), (h, w))
    fit = fit_beam_angles(
        xyz, valid, columns, beam_to_lidar=beam_to_lidar, lidar_to_sensor=lidar_to_sensor
    )
    return shift_from_azimuths(fit.beam_azimuth_deg, w)


def pixel_shift_from_image(staggered: np.ndarray, destaggered: np.ndarray) -> np.ndarray:
    """(H,) int64 shift s[r] with ``destaggered[r, c] ~ staggered[r, (c - s[r]) % W]``.

    Finds each row's circular cross-correlation peak (FFT), so the two images may be in
    different units (the cloud's `range` field in mm, the driver's range image in 4 mm or
    auto-scaled units). Shifts are returned in (-W/2, W/2].

    Args:
        staggered: (H, W) values of the staggered cloud (e.g. its `range` field).
        destaggered: (H, W) the driver's destaggered image of the same scan.
    """
    a = np.asarray(staggered, dtype=np.float64)
    b = np.asarray(destaggered, dtype=np.float64)
    a = a - a.mean(axis=1, keepdims=True)
    b = b - b.mean(axis=1, keepdims=True)
    w = a.shape[1]
    corr = np.fft.irfft(np.fft.rfft(b, axis=1) * np.conj(np.fft.rfft(a, axis=1)), n=w, axis=1)
    shift = np.argmax(corr, axis=1).astype(np.int64)
    return np.where(shift > w // 2, shift - w, shift)


def pixel_shift_from_timestamps(t: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """(H,) int64 shift of a DESTAGGERED organized cloud from its per-point times.

    Point (r, c) was measured at column ``m = (c - shift[r]) % W``, and times grow with m, so
    each row's shift is the most common ``(c - m) % W`` with m the rank of the point's time
    among the scan's column times (or t scaled to [0, W-1] when columns share times).

    Args:
        t: (H, W) per-point time from scan start (any unit, linear in the column).
        valid: optional (H, W) bool; all points are used by default (times exist without
            returns too).
    """
    t = np.asarray(t, dtype=np.float64)
    h, w = t.shape
    times = np.unique(t)
    if len(times) == w:  # one distinct time per measurement column: its rank is the column
        m = np.searchsorted(times, t)
    elif len(times) > 1:
        m = np.round((t - times[0]) * (w - 1) / (times[-1] - times[0])).astype(np.int64)
    else:
        return np.zeros(h, dtype=np.int64)
    diff = (np.arange(w)[None, :] - m) % w
    if valid is not None:
        diff = np.where(valid, diff, -1)
    rows = np.repeat(np.arange(h), w)
    counts = np.bincount(rows * (w + 1) + diff.reshape(-1) + 1, minlength=h * (w + 1))
    shift = np.argmax(counts.reshape(h, w + 1)[:, 1:], axis=1).astype(np.int64)
    return np.where(shift > w // 2, shift - w, shift)
