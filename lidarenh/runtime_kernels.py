"""Compiled per-pixel passes of the exported SR runtime (numba).

The exported SR model's input normalisation and its output's denormalisation, clamp at 0 and
validity mask were numpy passes over every pixel (``log1p`` / ``expm1`` of float32 are libm
calls per element on CPUs without AVX-512, and each pass wrote a full-size temporary). Here
each is one pass that computes only where the scan has a return and writes 0 elsewhere, with
the float32 arithmetic of the numpy expressions they replace (no fast-math), so the values are
the same bits for every finite input (tests/export/test_runtime_exact.py):

- :func:`normalized_input`: ``(log1p(max(x, 0)) / log1p(scale)) * valid`` (or ``max(x, 0) /
  scale * valid`` for the linear transform);
- :func:`masked_output`: ``max(expm1(y * log1p(scale)), 0) * repeat(valid)`` (or ``max(y *
  scale, 0) * ...``), in place, the low-resolution validity read under each output pixel
  instead of a repeated copy of it.

Compiled on first use and cached beside this file (or in numba's user cache).
"""

from __future__ import annotations

import math

import numba
import numpy as np

_JIT = dict(cache=True, nogil=True, error_model="numpy")  # x / 0 = inf, as numpy


def factor(norm: dict) -> tuple[bool, np.float32]:
    """(log1p transform?, the float32 the numpy expressions divide / multiply by) of a card's
    normalization."""
    log1p = norm.get("transform", "linear") == "log1p"
    scale = float(norm.get("scale", 1.0))
    return log1p, np.float32(math.log1p(scale) if log1p else scale)


@numba.njit(**_JIT)
def normalized_input(image, valid, log1p, divisor):
    """(H, W) float32 network input of a (H, W) float32 image: 0 where `valid` is False."""
    out = np.zeros(image.shape, np.float32)
    for i in range(image.shape[0]):
        for j in range(image.shape[1]):
            if valid[i, j]:
                x = image[i, j]
                if x < 0:
                    x = np.float32(0.0)
                out[i, j] = (np.log1p(x) if log1p else x) / divisor
    return out


@numba.njit(**_JIT)
def masked_output(y, valid, scale, log1p, multiplier):
    """Denormalise the (sH, sW) float32 network output `y` in place: clamped at 0, and 0 under
    every low-resolution pixel that has no return (`valid` (H, W), `scale` = s)."""
    for i in range(y.shape[0]):
        for j in range(y.shape[1]):
            if valid[i // scale, j // scale]:
                v = y[i, j] * multiplier
                if log1p:
                    v = np.expm1(v)
                y[i, j] = v if not v < 0 else np.float32(0.0)  # NaN stays, as np.maximum
            else:
                y[i, j] = 0.0
    return y
