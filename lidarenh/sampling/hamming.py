"""Hamming distances between binary descriptors (ORB's 32 bytes), as one compiled loop (numba).

numpy has no popcount: unpacking the bits to floats and taking ``|a| + |b| - 2 a.b`` costs a
matrix product of (N, 256) floats per pair of frames; here each pair of descriptors is four
64-bit XORs and popcounts. The counts are small integers, so the float32 result is exactly the
unpacked product's.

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
def _distances(a, b):
    """(Na, Nb) float32 differing bits of (Na, K) and (Nb, K) uint64 words."""
    out = np.empty((a.shape[0], b.shape[0]), np.float32)
    for i in range(a.shape[0]):
        for j in range(b.shape[0]):
            bits = np.uint64(0)
            for k in range(a.shape[1]):
                bits += _popcount(a[i, k] ^ b[j, k])
            out[i, j] = np.float32(bits)
    return out


def hamming_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(Na, Nb) float32 Hamming distances (differing bits) of (Na, D) and (Nb, D) uint8
    descriptors; D is padded with zero bytes to a multiple of 8 (zeros add no differing bit)."""
    pad = (-a.shape[1]) % 8
    words = [np.ascontiguousarray(np.pad(x, ((0, 0), (0, pad))) if pad else x).view(np.uint64)
             for x in (a, b)]
    return _distances(*words)
