"""Compiled per-point loops of the spherical projection (numba): the rings and columns.

The elevation-ring projection of an unorganized cloud does a handful of cheap steps per point:
the angles (numpy's SIMD arctan2 is fastest there), then the scan's tilt from an azimuth table,
the ring from a table of the elevation's tangent and the column; and the tilt fit itself, on a
few thousand far points. As numpy expressions the table steps are several passes over
temporaries each; as loops compiled here each is one pass (the returns and the nearest point
of each pixel: :mod:`lidarenh.sensor.pixel_kernels`; ``eval/bench_io.py`` measures the whole
against a plain read). Arithmetic is IEEE float32 as in the numpy expressions they replace
(no fast-math), so every path that projects a point finds the same pixel.

Compiled on first use and cached beside this file (or in numba's user cache when the package
is read-only), so later processes load the machine code in milliseconds.
"""

from __future__ import annotations

import numba
import numpy as np

_JIT = dict(cache=True, nogil=True, error_model="numpy")  # x / 0 = inf, as numpy
F32 = np.float32
PI = F32(np.pi)


@numba.njit(**_JIT)
def tilt(azimuth, ranges, slope, tables):
    """(N,) float32 elevation offset (deg) of each point from its ring, ``A + (B cos e + C sin
    e) / max(range, 0.5) + D sin e`` (:mod:`lidarenh.sensor.ring_search`) with A..D the rows
    of the (4, bins) `tables` at the bin of the point's azimuth among equal bins from -pi,
    and e the elevation of the tangent `slope` (straight up or down: sin e = +-1)."""
    bins = tables.shape[1]
    per_rad, top = F32(bins / (2 * np.pi)), F32(bins - 1)
    out = np.empty(azimuth.size, np.float32)
    for i in range(azimuth.size):
        slot = tilt_bin(azimuth[i], per_rad, top)
        t = min(max(slope[i], F32(-1e6)), F32(1e6))
        cos = F32(1) / np.sqrt(F32(1) + t * t)
        sin = t * cos
        out[i] = tables[0, slot] + tables[3, slot] * sin \
            + (tables[1, slot] * cos + tables[2, slot] * sin) / max(ranges[i], F32(0.5))
    return out


@numba.njit(inline="always", **_JIT)
def tilt_bin(azimuth, per_rad, top):
    """The tilt table's bin of a float32 `azimuth` (rad): ``(azimuth + pi) * per_rad``,
    clamped to [0, top] (non-decreasing in the azimuth)."""
    return np.int32(min(max((azimuth + PI) * per_rad, F32(0)), top))


@numba.njit(**_JIT)
def plain_columns(azimuth, rows, phase, w):
    """(N,) float32 column in [0, W) of a plain spherical geometry:
    ``((pi - azimuth - phase[row]) W / 2 pi + W / 2) mod W``."""
    per_rad = F32(w / (2 * np.pi))
    width, half = F32(w), F32(w / 2)
    out = np.empty(azimuth.size, np.float32)
    for i in range(azimuth.size):
        col = (PI - azimuth[i] - phase[rows[i]]) * per_rad + half
        if col >= width:
            col -= width
        if col < F32(0):
            col += width
        out[i] = col
    return out


@numba.njit(inline="always", **_JIT)
def _turn(u):
    """cos and sin of 2 pi u, |u| <= ~0.6, from the half angle's Taylor polynomials
    (error < 1e-4; a circular mean needs no more) and the double-angle formulas."""
    h = np.pi * u
    h2 = h * h
    s = h * (1.0 + h2 * (-1 / 6 + h2 * (1 / 120 + h2 * (-1 / 5040 + h2 / 362880))))
    c = 1.0 + h2 * (-0.5 + h2 * (1 / 24 + h2 * (-1 / 720 + h2 * (1 / 40320 - h2 / 3628800))))
    return 1.0 - 2.0 * s * s, 2.0 * s * c


@numba.njit(inline="always", **_JIT)
def _between(place, sectors):
    """The sector centres either side of `place` (centre k at k + 0.5) and the second's
    weight, periodic in azimuth."""
    t = place - 0.5
    below = np.floor(t)
    first = _wrap(int(below), sectors)
    return first, _wrap(first + 1, sectors), t - below


@numba.njit(inline="always", **_JIT)
def _wrap(k, n):
    """``k % n`` (Python's, >= 0), without the integer division when k is in [0, n] or -1
    (every sector index here): a division per point was half the tilt fit's time."""
    if k == n:
        return 0
    if k == -1:
        return n - 1
    return k if 0 <= k < n else k % n


@numba.njit(**_JIT)
def _unwrap(steps, have, gap):
    """Unwrap per-sector tilts measured modulo one ring `gap` (in place).

    A circular mean only knows the tilt to within a gap, and a sensor rolled by more than half
    a gap puts some sectors' points nearer the next ring. The tilt is smooth in azimuth (a
    roll or pitch is a sinusoid of it), so each sector is taken within half a gap of the one
    before, around the circle from the first sector with points; the whole is then shifted
    by whole gaps to a mean nearest 0 (rings are fitted over the recording, so a scan is
    level on average). Sectors without points get the circular interpolation of their
    neighbours."""
    sectors = steps.size
    filled = np.flatnonzero(have)
    if filled.size < 2:
        return
    for i in range(1, filled.size):
        step = steps[filled[i]] - steps[filled[i - 1]]
        steps[filled[i]] = steps[filled[i - 1]] + step - gap * np.round(step / gap)
    shift = gap * np.round(np.mean(steps[filled]) / gap)
    for k in filled:
        steps[k] -= shift
    for k in range(sectors):
        if have[k]:
            continue
        before, after = k - 1, k + 1  # the nearest sectors with points, circularly
        while not have[before % sectors]:
            before -= 1
        while not have[after % sectors]:
            after += 1
        w = (k - before) / (after - before)
        steps[k] = steps[before % sectors] * (1 - w) + steps[after % sectors] * w


@numba.njit(**_JIT)
def _ring_offsets(elevation, steps, first, second, weight, altitude, low, per_deg, table):
    """(M,) float64 offset (deg) of each fit point's levelled elevation from its nearest ring,
    the tilt ``steps`` interpolated between the sector centres `first` and `second`."""
    m, last = elevation.size, table.size - 1
    levelled = np.empty(m)
    for j in range(m):
        f, s = first[j], second[j]
        levelled[j] = elevation[j] - (steps[f] + (steps[s] - steps[f]) * weight[j])
    slot = np.empty(m, np.int32)
    for j in range(m):
        slot[j] = np.int32(min(max((levelled[j] - low) * per_deg, 0.0), float(last)))
    for j in range(m):
        levelled[j] -= altitude[table[slot[j]]]
    return levelled


@numba.njit(**_JIT)
def fit_tilt(elevation, azimuth, ranges, altitude, gap, low, per_deg, table, sectors,
             iterations, min_points):
    """The scan's tilt ``steps(azimuth) + a + b / range`` from far points (see
    lidarenh.sensor.tilt.scan_tilt_deg): `iterations` circular means of the offsets from the
    nearest ring per sector (on the circle of one `gap`), then ``a + b / range`` per sector by
    least squares on what is left (sectors with fewer than `min_points`: 0).

    Args:
        elevation, azimuth, ranges: (M,) the fit points (deg, rad, m).
        altitude: (H,) float64 ring elevations (deg); low, per_deg, table: the nearest-ring
            lookup (slot = (elevation - low) * per_deg).

    Returns:
        (sectors,) float64 each: steps at the sector centres, a, b.
    """
    m = elevation.size
    first, second = np.empty(m, np.int64), np.empty(m, np.int64)
    weight, sector = np.empty(m), np.empty(m, np.int64)
    for j in range(m):  # where each point sits between sector centres, once
        place = (azimuth[j] + np.pi) * (sectors / (2 * np.pi))
        first[j], second[j], weight[j] = _between(place, sectors)
        sector[j] = min(int(place), sectors - 1)
    steps = np.zeros(sectors)
    per_gap = 1.0 / gap
    have = np.zeros(sectors, np.bool_)
    for j in range(m):
        have[sector[j]] = True
    for iteration in range(iterations):
        turn = _ring_offsets(elevation, steps, first, second, weight, altitude, low, per_deg,
                             table)
        real, imag = np.zeros(sectors), np.zeros(sectors)
        for j in range(m):  # cos and sin of the offsets, several points per instruction
            turn[j] *= per_gap
        cosine, sine = np.empty(m), np.empty(m)
        for j in range(m):
            cosine[j], sine[j] = _turn(turn[j])
        for j in range(m):
            real[sector[j]] += cosine[j]
            imag[sector[j]] += sine[j]
        for k in range(sectors):
            steps[k] += np.arctan2(imag[k], real[k]) * (gap / (2 * np.pi))
        if iteration == 0:
            _unwrap(steps, have, gap)
    sums = np.zeros((5, sectors))  # n, sum x, sum y, sum xx, sum xy with x = 1 / range
    offsets = _ring_offsets(elevation, steps, first, second, weight, altitude, low, per_deg,
                            table)
    for j in range(m):
        k, y = sector[j], offsets[j]
        x = 1.0 / max(ranges[j], 0.5)
        sums[0, k] += 1.0
        sums[1, k] += x
        sums[2, k] += y
        sums[3, k] += x * x
        sums[4, k] += x * y
    a, b = np.zeros(sectors), np.zeros(sectors)
    for k in range(sectors):
        n, sx, sy, sxx, sxy = sums[0, k], sums[1, k], sums[2, k], sums[3, k], sums[4, k]
        det = n * sxx - sx * sx
        if n >= min_points and det > 1e-12 * max(n * sxx, 1e-300):
            b[k] = (n * sxy - sx * sy) / det
            a[k] = (sy - b[k] * sx) / n
    return steps, a, b


@numba.njit(**_JIT)
def slopes(p):
    """(N, 3) float32 points -> (N,) float32 x, y, elevation tangent z / sqrt(x^2 + y^2) and
    range (m) (x and y contiguous for numpy's arctan2). The points are first split into
    contiguous x, y, z so that the arithmetic runs several points per instruction."""
    n = p.shape[0]
    x, y, z = np.empty(n, np.float32), np.empty(n, np.float32), np.empty(n, np.float32)
    for i in range(n):
        x[i], y[i], z[i] = p[i, 0], p[i, 1], p[i, 2]
    slope, ranges = tangents(x, y, z)
    return x, y, slope, ranges


@numba.njit(**_JIT)
def tangents(x, y, z):
    """(N,) float32 elevation tangent z / sqrt(x^2 + y^2) and range (m) of contiguous (N,)
    float32 x, y, z (a point at the origin: NaN and 0)."""
    n = x.size
    slope, ranges = np.empty(n, np.float32), np.empty(n, np.float32)
    for i in range(n):
        squared = x[i] * x[i] + y[i] * y[i]
        slope[i] = z[i] / np.sqrt(squared)  # +-inf straight up or down: the table's ends
        ranges[i] = np.sqrt(squared + z[i] * z[i])
    return slope, ranges


@numba.njit(**_JIT)
def sample_beyond(elevation, azimuth, ranges, min_range, count):
    """`elevation`, `azimuth` and `ranges` (N,) at :func:`beyond_indices`."""
    pick = beyond_indices(ranges, min_range, count)
    return elevation[pick], azimuth[pick], ranges[pick]


@numba.njit(**_JIT)
def beyond_indices(ranges, min_range, count):
    """(M,) int64 every k-th of the points farther than `min_range` (NaN is not), k the
    number of such points // `count` (at least 1): ``flatnonzero(ranges > min_range)[::k]``
    in one pass."""
    n, beyond = ranges.size, 0
    for i in range(n):
        beyond += ranges[i] > min_range
    step = max(1, beyond // count)
    pick = np.empty((beyond + step - 1) // step, np.int64)
    seen, taken, due = 0, 0, 0  # due: the next multiple of step (no division per point)
    for i in range(n):
        if ranges[i] > min_range:
            if seen == due:
                pick[taken] = i
                taken += 1
                due += step
            seen += 1
    return pick


@numba.njit(**_JIT)
def slope_rings(slope, azimuth, ranges, tables, low, per, table):
    """(N,) int64 ring of each point by its levelled elevation tangent.

    The tilt ``d`` of :func:`tilt` (deg, from the (4, bins) `tables`) is removed as
    ``tan(e - d) = (t - tan d) / (1 + t tan d)`` (tan d by its Taylor series: |d| is a few
    degrees), then ``table[(tan(e - d) - low) * per]``, the slot clamped to the table.

    Loops split at the table reads (the tilt's in :func:`tilt`, then the ring table's): a
    gather keeps a loop from being vectorized, so the arithmetic between them runs in a loop of
    its own, several points per instruction (~3x faster than one loop doing all).
    """
    n = slope.size
    slot = _levelled_slots(slope, tilt(azimuth, ranges, slope, tables), low, per,
                           table.size - 1)
    out = np.empty(n, np.int64)
    for i in range(n):
        out[i] = table[slot[i]]
    return out


@numba.njit(inline="always", **_JIT)
def _rint(x):
    """Nearest integer of x >= 0, halves to even (as np.rint), without a libm call."""
    n = np.int32(x + 0.5)  # floor for x + 0.5 >= 0; int32: several points per instruction
    return n - np.int32(1) if (n - x == 0.5) & (n & 1 == 1) else n


@numba.njit(**_JIT)
def _levelled_slots(slope, tilt, low, per, last):
    """(N,) int32 slot of the ring table of each levelled tangent (see :func:`slope_rings`):
    straight up or down, or tilted past the horizontal, the table's end on that side."""
    rad = F32(np.pi / 180)
    slot = np.empty(slope.size, np.int32)
    for i in range(slope.size):
        d = tilt[i] * rad
        d2 = d * d
        tan_d = d * (F32(1) + d2 * (F32(1 / 3) + d2 * F32(2 / 15)))
        t = slope[i]
        below = F32(1) + t * tan_d
        place = ((t - tan_d) / below - low) * per
        place = min(max(place, 0.0), float(last))
        end = abs(t) == F32(np.inf) or below <= F32(0)
        slot[i] = (last if t > F32(0) else 0) if end else np.int32(place)
    return slot
