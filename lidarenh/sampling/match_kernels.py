"""Compiled loops of mutual-nearest-neighbour matching (numba): Hamming distances, argmins.

- :func:`hamming_distances`: numpy has no popcount; unpacking the bits to floats and taking
  ``|a| + |b| - 2 a.b`` costs a matrix product of (N, 256) floats per pair of frames; here each
  pair of ORB descriptors is four 64-bit XORs and popcounts. The counts are small integers, so
  the float32 result is exactly the unpacked product's.
- :func:`row_and_column_argmins`: a cost matrix's column argmins row by row, where
  ``np.argmin(cost, axis=0)`` walks it column by column; the first minimum wins, as in numpy.

Compiled on first use and cached beside this file (or in numba's user cache when the package
is read-only).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@intrinsic
def _popcount(typingctx, word):
    """Set bits of a uint64: LLVM's ctpop (one popcnt instruction where the CPU has it)."""
    def codegen(context, builder, signature, args):
        return builder.ctpop(args[0])

    return types.uint64(types.uint64), codegen


@numba.njit(**_JIT)
def _distances(a, b_words):
    """(Na, Nb) float32 differing bits of (Na, K) uint64 words and (K, Nb) ones (B's words
    transposed, so the inner loop runs along B and vectorizes)."""
    out = np.empty((a.shape[0], b_words.shape[1]), np.float32)
    bits = np.empty(b_words.shape[1], np.uint64)
    for i in range(a.shape[0]):
        bits[:] = 0
        for k in range(a.shape[1]):
            word, row = a[i, k], b_words[k]
            for j in range(row.size):
                bits[j] += _popcount(word ^ row[j])
        for j in range(bits.size):
            out[i, j] = np.float32(bits[j])
    return out


def hamming_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(Na, Nb) float32 Hamming distances (differing bits) of (Na, D) and (Nb, D) uint8
    descriptors; D is padded with zero bytes to a multiple of 8 (zeros add no differing bit)."""
    pad = (-a.shape[1]) % 8
    words_a, words_b = (
        np.ascontiguousarray(np.pad(x, ((0, 0), (0, pad))) if pad else x).view(np.uint64)
        for x in (a, b))
    return _distances(words_a, np.ascontiguousarray(words_b.T))


@numba.njit(**_JIT)
def _column_argmins(cost):
    """((Nb,) int64 index of each column's first minimum, True when a NaN was seen): row by
    row, so the update of all columns is one vectorized compare-and-select per row."""
    cols = np.zeros(cost.shape[1], np.int64)
    best = cost[0].copy()
    nan = best != best
    for i in range(1, cost.shape[0]):
        row = cost[i]
        for j in range(row.size):
            x = row[j]
            better = x < best[j]  # strict: the first minimum of the column stays
            nan[j] |= x != x
            best[j] = x if better else best[j]
            cols[j] = i if better else cols[j]
    return cols, nan.any()


def row_and_column_argmins(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(np.argmin(cost, axis=1), np.argmin(cost, axis=0))`` of an (Na, Nb) real matrix as
    (Na,) and (Nb,) int64. numpy's row argmin is already fast (contiguous); its column one
    walks the matrix column by column. numpy decides where a NaN is present (it ranks NaN
    first) or the matrix is empty (its error)."""
    rows = np.argmin(cost, axis=1)
    if cost.size == 0:
        return rows, np.argmin(cost, axis=0)
    cols, nan = _column_argmins(np.ascontiguousarray(cost))
    return rows, (np.argmin(cost, axis=0) if nan else cols)
