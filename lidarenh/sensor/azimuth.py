"""The pixels of a scan's points without an arctangent call per point (numba).

numpy's float32 ``arctan2`` is a SIMD loop only on AVX-512 machines; elsewhere it calls the C
library's ``atan2f`` once per point (~25 ns, more than the rest of a point's projection). A
point's pixel depends on its azimuth only through two monotone roundings: the tilt table's bin
(:func:`lidarenh.sensor.kernels.tilt_bin`) and the column. So the azimuths are approximated
(float32, 8 points per instruction, within 3 float32 steps of ``atan2f``), and only the points
whose bin or column is not the same at both ends of `ULPS` steps either side (a few per
thousand) get the exact ``atan2f``: every pixel is the one the exact azimuths give.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from lidarenh.sensor.kernels import F32, PI, _levelled_slots, _rint, tilt, tilt_bin

_JIT = dict(cache=True, nogil=True, error_model="numpy")
ULPS = F32(16)  # float32 steps either side of an approximate azimuth that hold atan2f's
BIG = F32(1e30)  # beyond: the approximation's x + y could overflow
# atan(u) / u as a polynomial in u^2 on |u| <= tan(pi / 8) (least squares, error < 3e-10)
_ATAN = tuple(F32(c) for c in (0.999999999393627, -0.3333330750792548, 0.19998211162948595,
                               -0.14239986351000758, 0.10572826113799716,
                               -0.060332486363219404))
_TAN_PI_8, _HALF_PI, _QUARTER_PI = F32(0.41421356237309503), F32(np.pi / 2), F32(np.pi / 4)


@numba.njit(inline="always", **_JIT)
def _atan2(y, x):
    """float32 arctan2 of float32 (y, x), not both 0, within 3 steps of atan2f (-0.0 taken
    as +0.0); one division, no branch: several points per instruction."""
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    num, den = (ax, ay) if swap else (ay, ax)
    far = num > _TAN_PI_8 * den  # atan t = pi / 4 + atan((t - 1) / (t + 1))
    den = den if den > F32(0) else F32(1)  # the origin: 0, not NaN
    u = ((num - den) if far else num) / ((num + den) if far else den)
    s = u * u
    c0, c1, c2, c3, c4, c5 = _ATAN
    a = u * (c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5)))))
    a = a + (_QUARTER_PI if far else F32(0))
    a = _HALF_PI - a if swap else a
    a = PI - a if x < F32(0) else a
    return -a if y < F32(0) else a


@numba.njit(**_JIT)
def approximate(x, y):
    """(N,) float32 azimuths of (N,) float32 x, y by :func:`_atan2` (0 at the origin); not
    within its bound where x or y is 0 or beyond `BIG` (:func:`special`)."""
    out = np.empty(x.size, np.float32)
    for i in range(x.size):
        out[i] = _atan2(y[i], x[i])
    return out


@numba.njit(**_JIT)
def exact(x, y):
    """(N,) float32 azimuths ``atan2f(y, x)`` of (N,) float32 x, y: the C library's, the one
    :func:`pixels` falls back on. numpy's float32 ``arctan2`` is that same call on most
    machines, but on AVX-512 ones a SIMD loop that rounds a few azimuths one step
    differently, which moves a point lying on a column boundary to the next column; every
    path that decides a pixel takes its exact azimuths from here."""
    out = np.empty(x.size, np.float32)
    for i in range(x.size):
        out[i] = math.atan2(y[i], x[i])
    return out


@numba.njit(inline="always", **_JIT)
def special(x, y):
    """Whether :func:`approximate` may miss ``atan2f(y, x)`` by more than its bound: x or y
    0 (signed zeros), or beyond `BIG` (where x + y could overflow)."""
    return (x == 0) | (y == 0) | (abs(x) > BIG) | (abs(y) > BIG)


@numba.njit(**_JIT)
def pixels(x, y, slope, ranges, tables, low, per, table, phase, w, stride):
    """(N,) int32 pixel of each point as :func:`ring_pixels` of the exact azimuths
    (:func:`exact`): of the approximate ones, and of the exact ones where those might give
    another."""
    rest = (tables, low, per, table, phase, w, stride)
    pixel, unsure = ring_pixels(slope, approximate(x, y), ranges, x, y, *rest, ULPS)
    redo = np.flatnonzero(unsure)
    exact = np.empty(redo.size, np.float32)
    for k in range(redo.size):
        exact[k] = math.atan2(y[redo[k]], x[redo[k]])
    pixel[redo] = ring_pixels(slope[redo], exact, ranges[redo], x[redo], y[redo], *rest,
                              F32(0))[0]
    return pixel


@numba.njit(**_JIT)
def ring_pixels(slope, azimuth, ranges, x, y, tables, low, per, table, phase, w, stride,
                ulps):
    """(N,) int32 pixel ``row * stride + column`` of each point, and (N,) bool whether it is
    not the same for every azimuth within `ulps` float32 steps of the given one, or the
    point's x, y are :func:`special`.

    The row as :func:`lidarenh.sensor.kernels.slope_rings`, the column as
    :func:`lidarenh.sensor.kernels.plain_columns` with the ring's `phase` (rad), rounded to the
    nearest (halves to even, W wraps to 0), of the azimuth `ulps` steps below the given one
    (the given one for 0), without the (N,) int64 rows and float32 columns in between.
    Loops split at the table reads (as slope_rings)."""
    n = slope.size
    shift = tilt(azimuth, ranges, slope, tables)
    slot = _levelled_slots(slope, shift, low, per, table.size - 1)
    # the tilts' array reused: the ring's phase of each point
    for i in range(n):
        row = table[slot[i]]
        slot[i] = row
        shift[i] = phase[row]
    per_rad, top = F32(tables.shape[1] / (2 * np.pi)), F32(tables.shape[1] - 1)
    col_per_rad, width, half = F32(w / (2 * np.pi)), F32(w), F32(w / 2)
    unsure = np.empty(n, np.bool_)
    for i in range(n):
        a = azimuth[i]
        d = ulps * (abs(a) * F32(2.0 ** -23) + F32(1e-9))
        lo, hi = a - d, a + d  # a pixel the same at both ends is the same between
        c, c_hi = _column(lo, shift[i], col_per_rad, half, width), \
            _column(hi, shift[i], col_per_rad, half, width)
        unsure[i] = (tilt_bin(lo, per_rad, top) != tilt_bin(hi, per_rad, top)) | (c != c_hi) \
            | special(x[i], y[i])
        slot[i] = slot[i] * stride + (c - w if c >= w else c)
    return slot, unsure


@numba.njit(inline="always", **_JIT)
def _column(azimuth, phase, per_rad, half, width):
    """The rounded column of ``(pi - azimuth - phase) * per_rad + half`` once W is added or
    taken, before W wraps to 0: non-increasing in the azimuth on each side of the column's
    0 and W, where it jumps between W and 0 (two azimuths on either side of one never give
    the same)."""
    col = (PI - azimuth - phase) * per_rad + half
    col = col - width if col >= width else col
    return _rint(col + width if col < F32(0) else col)
