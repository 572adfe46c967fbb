"""The exported SR runtime's output is the formula it had before its in-place masking.

"The same formula" is checked to 2 float32 ulps (the kernels) or 1e-5 (through the network),
not bit for bit: numpy's vectorised float32
log1p / expm1 (its SIMD loops differ between numpy builds; 2.4 differs from 2.3 by 1 ulp on
some inputs) and the C library's, which the compiled kernels call, may round differently.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import ROOT, shared_path


def test_exported_sr_output_is_masked_by_the_repeated_validity():
    from lidarenh.io.sources import open_recording
    from lidarenh.runtime import ExportedSuperResolver, _denormalize, _normalize

    folder = ROOT / "checkpoints" / "reference" / "sr-signal-x2"
    if not (folder / "model.json").is_file():
        pytest.skip("no exported reference signal SR model")
    frame = open_recording(shared_path("real/balm-os0-64-70scans"))[5]
    sr = ExportedSuperResolver(folder, threads=1)
    image, valid = frame.signal[:32, :256], frame.valid[:32, :256]  # a crop: a quick run
    x = _normalize(image, sr.norm) * valid
    y = np.maximum(_denormalize(sr.model(x[None, None].astype(np.float32))[0, 0], sr.norm), 0.0)
    keep = np.repeat(np.repeat(valid, 2, 0), 2, 1)
    expected = (y * keep).astype(np.float32)  # the formula before the in-place multiply
    found = sr(image, valid)
    assert 0 < (found > 0).mean() < 1 and np.array_equal(found > 0, expected > 0)
    # an ulp of the input's normalisation, through the network: a few ulps of the output
    np.testing.assert_allclose(found, expected, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("transform", ["log1p", "linear"])
def test_compiled_passes_give_the_numpy_bits(transform):
    """runtime_kernels against the numpy expressions they replace, on real BALM signal and on
    network-like outputs with negatives (which the clamp zeroes) and holes."""
    from lidarenh.io.sources import open_recording
    from lidarenh.runtime import _denormalize, _normalize
    from lidarenh.runtime_kernels import factor, kernels

    norm = {"transform": transform, "scale": 8192.0 if transform == "log1p" else 100.0}
    number = factor(norm)
    normalized_input, masked_output = kernels(transform)
    frame = open_recording(shared_path("real/balm-os0-64-70scans"))[7]
    image, valid = frame.signal.astype(np.float32), frame.valid
    assert 0.3 < valid.mean() < 1
    expected = (_normalize(image, norm) * valid).astype(np.float32)
    found = normalized_input(image, valid, number)
    assert np.array_equal(found == 0, expected == 0)
    np.testing.assert_array_max_ulp(found, expected, maxulp=2)
    y = np.random.default_rng(0).normal(0.4, 0.5, (128, 4096)).astype(np.float32)
    keep = np.repeat(np.repeat(valid, 2, 0), 2, 1)
    expected = (np.maximum(_denormalize(y, norm), 0.0) * keep).astype(np.float32)
    found = masked_output(y.copy(), valid, 2, number)
    assert (expected == 0).mean() > 0.3 and np.array_equal(found == 0, expected == 0)
    np.testing.assert_array_max_ulp(found, expected, maxulp=2)
