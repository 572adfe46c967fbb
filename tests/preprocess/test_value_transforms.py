"""Every normalisation transform gives the same values in its three back ends: torch
(lidarenh.preprocess.normalize), numpy (value_transforms' arrays, the exported runtime's
reference) and numba (lidarenh.runtime_kernels' per-pixel passes).

"The same" is to 4 float32 ulps, not bit for bit: numpy's SIMD log1p / expm1 (AVX-512 builds
differ from AVX2 ones by an ulp on some inputs), torch's vectorised ones and the C library's,
which numba calls, round differently (up to 2 ulps apart on this sweep, 3 after the division;
measured on an AVX-512 machine). Identical formulas stay within that; a formula written
differently in one back end (log(1 + x) for log1p, exp(y) - 1 for expm1) does not, as the
last test shows.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.preprocess.normalize import DEFAULT_NORMS, denormalize, normalize
from lidarenh.preprocess.value_transforms import (
    TRANSFORMS,
    denormalize_array,
    normalize_array,
)
from lidarenh.runtime_kernels import factor, kernels

ULPS = 4
# every transform of the table at the scales of the channels that use one, and at others
CASES = sorted({(t, s) for t, s in DEFAULT_NORMS.values()}
               | {(t, s) for t in TRANSFORMS for s in (1.0, 100.0, 65535.0)})


def sensor_values(scale: float) -> np.ndarray:
    """(256, 1024) float32: zeros, negatives, tiny values, a log-spaced sweep to 4 x scale."""
    rng = np.random.default_rng(7)
    sweep = np.geomspace(1e-6, 4 * scale, 200_000)
    values = np.concatenate([[0.0, -0.0, -1.0, -scale, 1e-30, 1.0, scale], sweep,
                             rng.uniform(0, 2 * scale, 256 * 1024 - 7 - len(sweep))])
    return values.astype(np.float32).reshape(256, 1024)


@pytest.mark.parametrize(("name", "scale"), CASES)
def test_forward_agrees_in_torch_numpy_and_numba(name, scale):
    x = sensor_values(scale)
    reference = normalize_array(x, name, scale)
    assert reference.dtype == np.float32
    torch_values = normalize(torch.from_numpy(x), name, scale).numpy()
    normalized_input, _ = kernels(name)
    numba_values = normalized_input(x, np.ones(x.shape, bool), factor({"transform": name,
                                                                        "scale": scale}))
    np.testing.assert_array_max_ulp(torch_values, reference, maxulp=ULPS)
    np.testing.assert_array_max_ulp(numba_values, reference, maxulp=ULPS)
    assert np.array_equal(reference[x <= 0], np.zeros((x <= 0).sum(), np.float32))
    np.testing.assert_allclose(normalize_array(np.float64(scale), name, scale), 1.0, rtol=1e-12)


@pytest.mark.parametrize(("name", "scale"), CASES)
def test_inverse_agrees_in_torch_numpy_and_numba(name, scale):
    y = np.linspace(-0.5, 2.0, 256 * 1024, dtype=np.float32).reshape(256, 1024)
    reference = np.maximum(denormalize_array(y, name, scale), 0.0)
    torch_values = denormalize(torch.from_numpy(y), name, scale).clamp_min(0).numpy()
    _, masked_output = kernels(name)
    numba_values = masked_output(y.copy(), np.ones(y.shape, bool), 1,
                                 factor({"transform": name, "scale": scale}))
    np.testing.assert_array_max_ulp(torch_values, reference, maxulp=ULPS)
    np.testing.assert_array_max_ulp(numba_values, reference, maxulp=ULPS)
    # and it is the inverse: back to the sensor values in float64
    x = sensor_values(scale).astype(np.float64).clip(0)
    np.testing.assert_allclose(denormalize_array(normalize_array(x, name, scale), name, scale),
                               x, rtol=1e-12, atol=1e-12 * scale)


def test_a_transform_outside_the_table_is_refused_by_every_back_end():
    from lidarenh.errors import ConfigError

    for call in (lambda: normalize_array(np.ones(2), "sqrt", 1.0),
                 lambda: normalize(torch.ones(2), "sqrt", 1.0),
                 lambda: kernels("sqrt"),
                 lambda: factor({"transform": "sqrt", "scale": 1.0})):
        with pytest.raises(ConfigError, match="'sqrt' is not one of"):
            call()


def test_a_formula_written_differently_is_caught():
    """The tolerance is tight enough: log(1 + x) / f(scale), the same transform on paper,
    lies farther than ULPS from log1p on the sweep's small values (and exp(y) - 1 from
    expm1 near 0)."""
    scale = 8192.0
    x = sensor_values(scale)
    denominator = TRANSFORMS["log1p"].unit(scale)
    other = (torch.log(1 + torch.from_numpy(x).clamp_min(0)) / denominator).numpy()
    with pytest.raises(AssertionError, match="ULP"):
        np.testing.assert_array_max_ulp(other, normalize_array(x, "log1p", scale), maxulp=ULPS)
    y = np.linspace(0, 1e-3, 10_000, dtype=np.float32)
    other = (torch.exp(torch.from_numpy(y) * denominator) - 1).numpy()
    with pytest.raises(AssertionError, match="ULP"):
        np.testing.assert_array_max_ulp(other, denormalize_array(y, "log1p", scale),
                                        maxulp=ULPS)
