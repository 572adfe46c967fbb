"""The exported SR runtime's output is the formula it had before its in-place masking."""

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
    assert 0 < (found > 0).mean() < 1 and np.array_equal(found, expected)
