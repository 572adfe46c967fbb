"""Compiled per-pixel passes of the exported SR runtime (numba).

The exported SR model's input normalisation and its output's denormalisation, clamp at 0 and
validity mask were numpy passes over every pixel (``log1p`` / ``expm1`` of float32 are libm
calls per element on CPUs without AVX-512, and each pass wrote a full-size temporary). Here
each is one pass that computes only where the scan has a return and writes 0 elsewhere, with
the float32 arithmetic of the numpy expressions they replace (no fast-math), so the values are
those of :func:`lidarenh.preprocess.value_transforms.normalize_array` to an ulp or two
(tests/export/test_runtime_exact.py, tests/preprocess/test_value_transforms.py):

- ``normalized_input(image, valid, divisor)``: ``f(max(x, 0)) / f(scale) * valid``;
- ``masked_output(y, valid, scale, multiplier)``: ``max(f^-1(y * f(scale)), 0) *
  repeat(valid)``, in place, the low-resolution validity read under each output pixel instead
  of a repeated copy of it.

``f`` and ``f^-1`` are the numpy functions that value_transforms' table names for the
transform: :func:`kernels` compiles the two passes around them, once per transform (numba
caches each beside this file, or in its user cache).
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from lidarenh.preprocess.value_transforms import transform

_JIT = dict(cache=True, nogil=True, error_model="numpy")  # x / 0 = inf, as numpy


def factor(norm: dict) -> np.float32:
    """The float32 ``f(scale)`` the passes divide / multiply by, of a card's normalization."""
    name, scale = norm.get("transform", "linear"), float(norm.get("scale", 1.0))
    return np.float32(transform(name, scale).unit(scale))


@functools.cache
def kernels(name: str) -> tuple:
    """(normalized_input, masked_output) compiled for the transform `name` (its numpy
    functions closed over: numba compiles them into the loops)."""
    spec = transform(name, 1.0)
    forward, inverse = getattr(np, spec.forward), getattr(np, spec.inverse)

    @numba.njit(**_JIT)
    def normalized_input(image, valid, divisor):
        """(H, W) float32 network input of a (H, W) float32 image: 0 where `valid` is False."""
        out = np.zeros(image.shape, np.float32)
        for i in range(image.shape[0]):
            for j in range(image.shape[1]):
                if valid[i, j]:
                    x = image[i, j]
                    if x < 0:
                        x = np.float32(0.0)
                    out[i, j] = forward(x) / divisor
        return out

    @numba.njit(**_JIT)
    def masked_output(y, valid, scale, multiplier):
        """Denormalise the (sH, sW) float32 network output `y` in place: clamped at 0, and 0
        under every low-resolution pixel that has no return (`valid` (H, W), `scale` = s)."""
        for i in range(y.shape[0]):
            for j in range(y.shape[1]):
                if valid[i // scale, j // scale]:
                    v = inverse(y[i, j] * multiplier)
                    y[i, j] = v if not v < 0 else np.float32(0.0)  # NaN stays, as np.maximum
                else:
                    y[i, j] = 0.0
        return y

    return normalized_input, masked_output
