"""Compiled per-pixel loops of the spherical projection (numba): the returns of a cloud, the
nearest point of each pixel and the images of the points kept.

Outputs are exactly those of the plain formulas (the nearest point of each pixel, ties: the
first in the cloud; float32 values copied, never recomputed); the loops are arranged for speed
(``eval/bench_io.py`` measures them against a plain read): pixels are numbered in rows padded
by a cache line, and the images are filled in one pass in point order.

Compiled on first use and cached beside this file, as :mod:`lidarenh.sensor.kernels`.
"""

from __future__ import annotations

import numba
import numpy as np

from lidarenh.sensor.kernels import _rint
from lidarenh.sensor.kernels import tangents as _tangents

_JIT = dict(cache=True, nogil=True, error_model="numpy")  # x / 0 = inf, as numpy
F32 = np.float32


# Pixels are numbered in rows padded by a cache line (``row * (W + ROW_PAD) + column``), as the
# winners of the nearest-point scatter were kept (rows W * 4 bytes apart, a multiple of 4 KiB,
# fell into the same L1 cache set).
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
    column`` (N,) int32, the points given as (N + 1,) arrays in point order (entry N is not
    read): `index` int64 (empty: the index is the point's), `ranges`, `x`, `y`, `z` and
    `signal` float32 (`signal` may be empty: no signal image), as :func:`split_returns` gives
    them. Returns also the (H * W,) float32 signal image (empty without one).

    One pass in point order: each point is written to its pixel when the pixel is empty or
    the point nearer than the one held (ties: the first), the comparisons of a winner array;
    the sources are read in order and nearly every pixel is written once (4x fewer random
    reads than gathering every image from the winners)."""
    stride, n, with_signal = w + ROW_PAD, ranges.size - 1, signal.size > 0
    point_index, values, points, channel = _empty_images(h * w, with_signal)
    per_row = 1.0 / stride  # the row of a pixel without an integer division
    for i in range(n):
        q = pixel[i]
        p = q - int(q * per_row) * ROW_PAD  # the pixel in rows of w
        if point_index[p] < 0 or ranges[i] < values[p]:
            point_index[p] = index[i] if index.size else i
            values[p] = ranges[i]
            points[p, 0], points[p, 1], points[p, 2] = x[i], y[i], z[i]
            if with_signal:
                channel[p] = signal[i]
    return point_index, values, points, channel


@numba.njit(**_JIT)
def second_fill(pixel, index, ranges, first, first_range, w, n):
    """The second-return layer: (H * W,) int64 index of the nearest of the points that fell
    into a pixel after its :func:`nearest_fill` point `first` (-1 = none), ties the first.

    Args:
        pixel: (N,) padded pixel of each point, as :func:`nearest_fill`; index: (N,) int64
            cloud index of each point (empty: the index is the point's); ranges: (N,) float32;
            first, first_range: (H * W,) the first layer's point index and range; w: width;
            n: how many of the points to read (entries past `n` are not).

    A point at exactly the first point's range is left out (an exact copy of it: a copy can
    never be another return)."""
    stride = w + ROW_PAD
    second = np.full(first.size, -1, np.int64)
    held = np.zeros(first.size, np.float32)
    per_row = 1.0 / stride
    for i in range(n):
        q = pixel[i]
        p = q - int(q * per_row) * ROW_PAD
        j = index[i] if index.size else i
        if j == first[p] or ranges[i] == first_range[p]:
            continue
        if second[p] < 0 or ranges[i] < held[p]:
            second[p] = j
            held[p] = ranges[i]
    return second


@numba.njit(**_JIT)
def _empty_images(pixels, with_signal):
    """(pixels,) int64 -1, float32 0, (pixels, 3) float32 0 and (pixels or 0,) float32 0."""
    point_index, values = np.empty(pixels, np.int64), np.empty(pixels, np.float32)
    points = np.empty((pixels, 3), np.float32)
    channel = np.empty(pixels if with_signal else 0, np.float32)
    point_index[:] = -1
    values[:] = 0
    points[:] = 0
    channel[:] = 0
    return point_index, values, points, channel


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


@numba.njit(**_JIT)
def sequence_columns(rows, cols, w):
    """(N,) float64 whole columns of points kept ring by ring, in file order: each point's
    rounded column, except that a point whose ring's previous point (in the file) holds that
    column moves one column on in the turn's sense when that is within one column of its own
    (a laser's successive firings are successive columns; an HDL-64E fires every 7th time
    half a step after the last, which rounding puts on the last one's column).

    Args:
        rows: (N,) int64 ring of each point; cols: (N,) float column; w: image width.
    """
    n = rows.size
    out = np.empty(n, np.float64)
    # the turn's sense: the median sign of the column steps along each ring
    up = 0
    for i in range(1, n):
        if rows[i] == rows[i - 1]:
            d = (cols[i] - cols[i - 1] + w / 2) % w - w / 2
            up += 1 if d > 0 else -1 if d < 0 else 0
    sense = 1 if up >= 0 else -1
    last_row, last_col = -1, -1
    for i in range(n):
        c = int(np.rint(cols[i])) % w
        if rows[i] == last_row and c == last_col:
            moved = (c + sense) % w
            if abs((cols[i] - moved + w / 2) % w - w / 2) <= 1.0:
                c = moved
        out[i] = c
        last_row, last_col = rows[i], c
    return out
