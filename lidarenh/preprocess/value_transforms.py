"""The value transforms of the per-channel normalisation: one table for every back end.

A channel's values go from sensor units ``x >= 0`` to normalised units by
``y = f(max(x, 0)) / f(scale)`` and back by ``x = f^-1(y * f(scale))``
(:mod:`lidarenh.preprocess.normalize` says which channel uses which ``f`` and why). Each entry
of :data:`TRANSFORMS` names ``f`` and ``f^-1`` by the element-wise function that numpy, torch
and numba (numba compiles numpy's functions) all have under that name, and gives ``f(scale)``
in float64. The three back ends read this table and nothing else:

- torch: :func:`lidarenh.preprocess.normalize.normalize` / ``denormalize`` (training, the
  checkpoint's sampler, the export's inputs), ``getattr(torch, name)``;
- numpy: :func:`normalize_array` / :func:`denormalize_array` here (the exported runtime's
  reference), ``getattr(numpy, name)``;
- numba: :func:`lidarenh.runtime_kernels.kernels` (the exported runtime's per-pixel passes),
  ``numpy``'s function compiled into the loop.

A new transform is one entry here; tests/preprocess/test_value_transforms.py runs every entry
through the three back ends and fails if they disagree. This module imports neither torch nor
numba, so the exported runtime can read it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lidarenh.errors import ConfigError


@dataclass(frozen=True)
class Transform:
    """``f`` and its inverse by name (a function of numpy, torch and numba alike) and
    ``f(scale)`` in float64. The identity is ``positive`` (``+x``: the same bits, -0.0 and
    NaN included)."""

    forward: str
    inverse: str
    unit: Callable[[float], float]


TRANSFORMS: dict[str, Transform] = {
    "linear": Transform("positive", "positive", float),
    "log1p": Transform("log1p", "expm1", math.log1p),
}


def transform(name: str, scale: float) -> Transform:
    """The entry `name` of :data:`TRANSFORMS`, checked with its `scale`; raises ConfigError
    naming what is wrong."""
    if name not in TRANSFORMS:
        raise ConfigError(f"normalisation transform {name!r} is not one of {tuple(TRANSFORMS)}")
    if not scale > 0:
        raise ConfigError(f"normalisation scale must be positive, found {scale}")
    return TRANSFORMS[name]


def normalize_array(x: np.ndarray, name: str, scale: float) -> np.ndarray:
    """numpy: sensor units -> normalised units, ``f(max(x, 0)) / f(scale)`` (no mask)."""
    spec = transform(name, scale)
    return getattr(np, spec.forward)(np.maximum(x, 0.0)) / spec.unit(float(scale))


def denormalize_array(y: np.ndarray, name: str, scale: float) -> np.ndarray:
    """numpy: normalised units -> sensor units, ``f^-1(y * f(scale))`` (no mask, no clamp)."""
    spec = transform(name, scale)
    return getattr(np, spec.inverse)(y * spec.unit(float(scale)))
