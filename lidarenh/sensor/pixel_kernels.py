"""Compiled per-pixel loops of the spherical projection (numba): the returns of a cloud, the
nearest point of each pixel and the images of the points kept.

Outputs are exactly those of the plain formulas (the nearest point of each pixel, ties: the
first in the cloud; float32 values copied, never recomputed); the loops are arranged for speed
(``eval/bench_io.py`` measures them against a plain read): the winners are kept in rows padded
by a cache line, and the images are filled by gathers from arrays with one extra entry for the
empty pixel, so no loop branches on whether a pixel has a point.

Compiled on first use and cached beside this file, as :mod:`lidarenh.sensor.kernels`.
"""

from __future__ import annotations

import numba
import numpy as np

from lidarenh.sensor.kernels import _rint
from lidarenh.sensor.kernels import tangents as _tangents

_JIT = dict(cache=True, nogil=True, error_model="numpy")  # x / 0 = inf, as numpy
F32 = np.float32


# The nearest-point scatter keeps its winners in rows padded by a cache line: a cloud in
# firing order visits every row at nearly the same column in turn, and rows W * 4 bytes apart
# (a multiple of 4 KiB) would all fall into the same L1 cache set (4x slower on BALM).
ROW_PAD = 16


@numba.njit(**_JIT)
def nearest_per_pixel(rows, cols, ranges, source, xyz, w, pixels):
    """The nearest point of each pixel (ties: the first), as flat images.

    Args:
        rows: (N,) int64 row; cols: (N,) float column, rounded to the nearest pixel
            (W wraps to 0); ranges: (N,) float32 m; source: (N,) int64 index of each point in
            the cloud `xyz` (M, 3) float32; w: image width; pixels: H * W.

    Returns:
        (pixels,) int64 point index (-1 = empty), (pixels,) float32 range and (pixels, 3)
        float32 xyz (0 = empty).
    """
    n = rows.size
    index, image = np.empty(n + 1, np.int64), np.empty(n + 1, np.float32)
    x, y, z = np.empty(n + 1, np.float32), np.empty(n + 1, np.float32), np.empty(n + 1, np.float32)
    for i in range(n):
        j = source[i]
        index[i], image[i] = j, ranges[i]
        x[i], y[i], z[i] = xyz[j, 0], xyz[j, 1], xyz[j, 2]
    index[n], image[n], x[n], y[n], z[n] = -1, 0, 0, 0, 0
    pixel = padded_pixels(rows, cols, w, w + ROW_PAD)
    point_index, values, points, _ = nearest_fill(pixel, index, image, x, y, z, image[:0], w,
                                                  pixels // w)
    return point_index, values, points


@numba.njit(**_JIT)
def nearest_fill(pixel, index, ranges, x, y, z, signal, w, h):
    """:func:`nearest_per_pixel` of N points by their padded pixel ``row * (w + ROW_PAD) +
    column`` (N,) int32, the points given as (N + 1,) arrays in point order whose last entry
    is the empty pixel's (index -1, the rest 0): `index` int64 (empty: the index is the
    point's), `ranges`, `x`, `y`, `z` and `signal` float32 (`signal` may be empty: no signal
    image), as :func:`split_returns` gives them. Returns also the (H * W,) float32 signal
    image (empty without one)."""
    stride = w + ROW_PAD
    winner = nearest_winners(pixel, ranges, h * stride)
    return fill_pixels(winner, w, stride, index, ranges, x, y, z, signal)


@numba.njit(**_JIT)
def padded_pixels(rows, cols, w, stride):
    """(N,) int32 ``row * stride + column`` of each point, the column `cols` rounded to the
    nearest (halves to even, W wraps to 0)."""
    out = np.empty(rows.size, np.int32)
    for i in range(rows.size):
        col = _rint(cols[i])
        col = col - w if col >= w else col
        out[i] = np.int32(rows[i] * stride + col)
    return out


@numba.njit(**_JIT)
def nearest_winners(pixel, ranges, size):
    """(size,) int32 the nearest of the N points `pixel` of each padded pixel (ties: the
    first); N = none. `ranges` (>= N,) float32."""
    n = pixel.size
    winner = np.full(size, n, np.int32)
    for i in range(n):
        p = pixel[i]
        held = winner[p]
        if held == n or ranges[i] < ranges[held]:
            winner[p] = i
    return winner


@numba.njit(**_JIT)
def fill_pixels(winner, w, stride, index, image, x, y, z, signal):
    """(H * W,) int64 `index`, float32 `image` and (H * W, 3) float32 (x, y, z) of each
    pixel's winner (padded rows of `stride`; entry N of each array: the empty pixel's; an
    empty `index`: the winner itself, -1 for N), and the float32 `signal` image (empty when
    `signal` is). A loop per output: fewer streams at a time run faster."""
    h, n = winner.size // stride, image.size - 1
    point_index, values = np.empty(h * w, np.int64), np.empty(h * w, np.float32)
    points = np.empty((h * w, 3), np.float32)
    if index.size == 0:  # every point of the cloud: the index is the winner's
        for row in range(h):
            for c in range(w):
                k = winner[row * stride + c]
                point_index[row * w + c] = k if k < n else -1
    else:
        for row in range(h):
            for c in range(w):
                point_index[row * w + c] = index[winner[row * stride + c]]
    for row in range(h):
        for c in range(w):
            values[row * w + c] = image[winner[row * stride + c]]
    for row in range(h):
        for c in range(w):
            k = winner[row * stride + c]
            p = row * w + c
            points[p, 0], points[p, 1], points[p, 2] = x[k], y[k], z[k]
    channel = np.empty(h * w if signal.size else 0, np.float32)
    if signal.size:
        for row in range(h):
            for c in range(w):
                channel[row * w + c] = signal[winner[row * stride + c]]
    return point_index, values, points, channel


@numba.njit(**_JIT)
def gather_values(values, point_index):
    """(P,) float32 of the per-point `values` (N,) at `point_index` (P,); 0 where -1."""
    out = np.zeros(point_index.size, np.float32)
    for pixel in range(point_index.size):
        i = point_index[pixel]
        if i >= 0:
            out[pixel] = values[i]
    return out


@numba.njit(inline="always", **_JIT)
def _is_return(x, y, z):
    """A point is a return: x, y and z finite and not all 0 (float32)."""
    return np.isfinite(x) & np.isfinite(y) & np.isfinite(z) & ((x != 0) | (y != 0) | (z != 0))


@numba.njit(**_JIT)
def cloud_points(x, y, z):
    """(N,) x, y, z fields (any layout, e.g. views of a structured cloud) -> (N, 3) float32
    points, NaN where a point is not a return, and the (N,) bool returns: finite and not at
    the origin. One pass instead of a stack, a cast and four masks."""
    n = x.size
    points = np.empty((n, 3), np.float32)
    returns = np.empty(n, np.bool_)
    nan = F32(np.nan)
    for i in range(n):
        px, py, pz = F32(x[i]), F32(y[i]), F32(z[i])
        hit = _is_return(px, py, pz)
        returns[i] = hit
        points[i, 0], points[i, 1], points[i, 2] = (px, py, pz) if hit else (nan, nan, nan)
    return points, returns


@numba.njit(**_JIT)
def split_returns(x, y, z, v):
    """The R returns of a cloud (finite in float32 and not at the origin, as
    :func:`cloud_points`), in cloud order, as contiguous (R + 1,) arrays whose extra entry R
    is the empty pixel's for :func:`nearest_fill`.

    Args:
        x, y, z: (N,) fields (any layout and float type, e.g. views of a structured cloud).
        v: (N,) per-point values (the signal), or an empty array.

    Returns:
        float32 x, y, z (0 last), elevation tangent (as
        :func:`lidarenh.sensor.kernels.tangents`), range (m, 0 last), `v` as float32 (0 last;
        empty without `v`), and the (R + 1,) int64 index of each return in the cloud (-1
        last), or an empty index when every point is a return (the index is then k).
    """
    n, with_values = x.size, v.size > 0
    px, py, pz = np.empty(n + 1, np.float32), np.empty(n + 1, np.float32), \
        np.empty(n + 1, np.float32)
    pv = np.empty(n + 1 if with_values else 0, np.float32)
    hit = np.empty(n, np.bool_)
    r = 0
    for i in range(n):  # copy all, count the returns: one pass over the usual file
        a, b, c = F32(x[i]), F32(y[i]), F32(z[i])
        px[i], py[i], pz[i] = a, b, c
        if with_values:  # in the same pass: the cloud's lines are read once (2x faster)
            pv[i] = v[i]
        hit[i] = _is_return(a, b, c)
        r += hit[i]
    index = np.empty(0 if r == n else r + 1, np.int64)
    if r < n:
        k = 0
        for i in range(n):  # compacted in place: k <= i
            if hit[i]:
                index[k], px[k], py[k], pz[k] = i, px[i], py[i], pz[i]
                if with_values:
                    pv[k] = pv[i]
                k += 1
        index[r] = -1
    px[r], py[r], pz[r] = 0, 0, 0
    if with_values:
        pv[r] = 0
    px, py, pz = px[:r + 1], py[:r + 1], pz[:r + 1]
    slope, ranges = _tangents(px, py, pz)
    return px, py, pz, slope, ranges, pv[:r + 1], index
