"""Compiled per-pixel loops of the paper's 8-bit preprocessing (numba).

Each replaces a chain of numpy passes with one or two passes and no temporaries, and gives the
same bits as the numpy expression it replaces (eval/bench_pipeline.py measures the stages):

- :func:`select_pair`: the k-th and (k+1)-th smallest valid value, in one pass where a sample
  brackets them, else by :func:`order_statistics`, a radix select over the float32 bit patterns
  (for non-negative floats the bit pattern orders as the value) in two passes, instead of
  np.percentile's copy and partition;
- :func:`scale_to_uint8`: ``rint(clip(values * factor, 0, 255))``, 0 where invalid;
- :func:`keep_or_lut`: the paper's "bright pixels kept, the rest CLAHE + gamma, empty pixels
  black" selection.

Arithmetic is IEEE float32 as in numpy (no fast-math). Compiled on first use and cached beside
this file (or in numba's user cache when the package is read-only).
"""

from __future__ import annotations

import numba
import numpy as np

_JIT = dict(cache=True, nogil=True, error_model="numpy")  # x / 0 = inf, as numpy
F32 = np.float32
HIGH_BINS = 1 << 16  # the radix select's first pass: the top 16 bits of a float32
NOT_FINITE = np.uint32(0x7F800000)  # bit patterns at or above it are inf or NaN (sign clear)
SIGN = np.uint32(0x80000000)
SAMPLE = 4096  # select_pair's sample: sorting it costs little beside a pass over the image


@numba.njit(**_JIT)
def _high_histogram(bits, valid):
    """(counts of the valid values' top 16 bits (65536,) int64, number of valid values,
    largest valid bit pattern, True when a valid value is negative (sign bit, -0.0 included),
    infinite or NaN: the caller then falls back to numpy)."""
    counts = np.zeros(HIGH_BINS, np.int64)
    n, top, bad = 0, np.uint32(0), False
    for i in range(bits.size):
        if valid[i]:
            b = bits[i]
            bad |= (b & SIGN) != 0 or b >= NOT_FINITE
            counts[b >> 16] += 1
            top = max(top, b)
            n += 1
    return counts, n, top, bad


@numba.njit(**_JIT)
def _rank_bin(counts, k):
    """(bin holding the k-th smallest (0-based) of the counted values, k's rank in that bin)."""
    before = 0
    for b in range(counts.size):
        if before + counts[b] > k:
            return b, k - before
        before += counts[b]
    return counts.size - 1, k - before  # not reached for k < the number counted


@numba.njit(**_JIT)
def order_statistics(bits, valid, k):
    """The k-th and (k+1)-th smallest (0-based) valid values' bit patterns.

    Args:
        bits: (N,) uint32, float32 values viewed as their bit patterns.
        valid: (N,) bool, the values to rank.
        k: 0 <= k < number of valid values; the (k+1)-th is clamped to the largest value.

    Returns:
        (ok, low bits, high bits, largest valid bits, number of valid values); ok is False when
        a valid value is negative, infinite or NaN (their bit patterns do not order as values),
        and the other fields are then meaningless.
    """
    counts, n, top, bad = _high_histogram(bits, valid)
    if bad or n == 0:
        return False, np.uint32(0), np.uint32(0), top, n
    hi_bin, rank = _rank_bin(counts, k)
    k1 = min(k + 1, n - 1)
    next_bin, next_rank = _rank_bin(counts, k1)
    # second pass: the low 16 bits within the bin of k (and of k + 1, when that is another bin)
    low = np.zeros(HIGH_BINS, np.int64)
    next_low = np.zeros(HIGH_BINS, np.int64)
    for i in range(bits.size):
        if valid[i]:
            b = bits[i]
            if (b >> 16) == hi_bin:
                low[b & 0xFFFF] += 1
            elif (b >> 16) == next_bin:
                next_low[b & 0xFFFF] += 1
    lo_bits = np.uint32((hi_bin << 16) | _rank_bin(low, rank)[0])
    upper = low if next_bin == hi_bin else next_low
    hi_bits = np.uint32((next_bin << 16) | _rank_bin(upper, next_rank)[0])
    return True, lo_bits, hi_bits, top, n


@numba.njit(**_JIT)
def scale_to_uint8(values, valid, factor):
    """(N,) uint8 ``rint(clip(values * factor, 0, 255))`` (halves to even), 0 where not valid.

    Args:
        values: (N,) float32, finite and non-negative where valid (clip's NaN case is not
            handled: the caller checks first).
        valid: (N,) bool.
        factor: float32 255 / scale.
    """
    out = np.empty(values.size, np.uint8)
    for i in range(values.size):
        if valid[i]:
            x = min(max(values[i] * factor, F32(0.0)), F32(255.0))
            out[i] = np.uint8(np.rint(x))
        else:
            out[i] = 0
    return out


@numba.njit(**_JIT)
def keep_or_lut(image, other, lut, valid, threshold):
    """(N,) uint8: ``image`` where it is >= threshold, else ``lut[other]``; 0 where not valid.

    Args:
        image, other: (N,) uint8 (the 8-bit image and its CLAHE).
        lut: (256,) uint8 lookup table (the gamma transform).
        valid: (N,) bool.
        threshold: int64; for a real p_thresh, ceil(p_thresh) gives the same choice on
            integers (an integer compare: the loop has no int-to-float conversion).
    """
    out = np.empty(image.size, np.uint8)
    for i in range(image.size):
        x = image[i]
        kept = x if np.int64(x) >= threshold else lut[other[i]]  # selects, no branch
        out[i] = kept if valid[i] else np.uint8(0)
    return out


@numba.njit(**_JIT)
def _window(bits, valid, low, high):
    """One pass: (False when a valid value is negative, infinite or NaN, the number of valid
    values whose bits are below `low`, the valid bit patterns in [low, high], the largest)."""
    window = np.empty(bits.size, np.uint32)
    below, m, top, bad = 0, 0, np.uint32(0), False
    for i in range(bits.size):
        if valid[i]:
            b = bits[i]
            bad |= b >= NOT_FINITE  # sign-bit patterns are above it too
            top = max(top, b)
            below += b < low
            window[m] = b  # kept only when in the window: m moves on then (no branch)
            m += (b >= low) & (b <= high)
    return not bad, below, window[:m], top


def select_pair(bits: np.ndarray, valid: np.ndarray, k: int, n: int) -> tuple:
    """:func:`order_statistics` (same arguments and result, `n` the number of valid values),
    mostly in one pass: a strided sample of about SAMPLE values brackets ranks k and k + 1 by
    a wide margin (8 standard deviations of a sample rank), one pass counts the values below
    the bracket and keeps those inside, and a partition of those few finds the two. Where the
    bracket misses (a sample unlike the image), :func:`order_statistics` decides."""
    k1 = min(k + 1, n - 1)
    step = (bits.size // SAMPLE) | 1  # odd: the sample does not fall on the same columns
    sample = np.sort(bits[::step][valid[::step]]) if step > 1 else bits[:0]
    if sample.size >= 64:
        p = k / max(n - 1, 1)
        centre, margin = p * (sample.size - 1), 4 * np.sqrt(sample.size * p * (1 - p)) + 8
        lo, hi = int(np.floor(centre - margin)), int(np.ceil(centre + margin))
        low = sample[lo] if lo >= 0 else np.uint32(0)
        high = sample[hi] if hi < sample.size else np.uint32(0xFFFFFFFF)
        ok, below, window, top = _window(bits, valid, np.uint32(low), np.uint32(high))
        if not ok:
            return False, np.uint32(0), np.uint32(0), top, n
        if below <= k and k1 < below + window.size:
            window = np.partition(window, (k - below, k1 - below))
            return True, window[k - below], window[k1 - below], top, n
    return order_statistics(bits, valid, k)
