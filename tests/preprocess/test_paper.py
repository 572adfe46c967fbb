"""The paper's preprocessing: gamma, CLAHE below p_thresh, on real Ouster signal images."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.preprocess.paper import (
    P_THRESH,
    clahe,
    gamma_correct,
    paper_preprocess,
    preprocess_range,
    preprocess_signal,
    to_uint8,
)
from tests.conftest import shared_path


@pytest.fixture(scope="module")
def lab_frame():
    from lidarenh.io.ouster.pcap_osf import open_ouster

    return open_ouster(shared_path("ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf"))[1]


def test_gamma_identity_endpoints_and_brightening():
    ramp = np.arange(256, dtype=np.uint8).reshape(16, 16)
    assert np.array_equal(gamma_correct(ramp, 1.0), ramp)
    out = gamma_correct(ramp, 2.0)
    assert out[0, 0] == 0 and out[-1, -1] == 255
    assert (out.astype(int) >= ramp).all() and (np.diff(out.ravel().astype(int)) >= 0).all()
    assert out[8, 0] == round(255 * (128 / 255) ** 0.5)


def test_exceptions():
    with pytest.raises(ValueError, match="uint8"):
        gamma_correct(np.zeros((4, 4), np.float32))
    with pytest.raises(ValueError, match="2-D"):
        to_uint8(np.zeros((2, 4, 4)))
    with pytest.raises(ValueError, match="kind"):
        paper_preprocess(np.ones((4, 4), np.float32), "colour")


def test_signal_keeps_bright_pixels_and_lifts_dark_ones(lab_frame):
    signal, valid = lab_frame.signal, lab_frame.valid
    u8 = to_uint8(signal, valid)
    out = preprocess_signal(signal, valid)
    assert out.dtype == np.uint8 and out.shape == signal.shape
    bright = u8 >= P_THRESH
    assert bright.any() and np.array_equal(out[bright], u8[bright])
    assert (out[~valid] == 0).all()
    dark = valid & ~bright
    # The paper's purpose: dark signal images get brighter and gain contrast.
    assert out[dark].mean() > 1.2 * u8[dark].mean()
    assert out[dark].std() > u8[dark].std()
    expected = gamma_correct(clahe(u8), 1.5)[dark]
    assert np.array_equal(out[dark], expected)


def test_range_is_gamma_of_scaled_range(lab_frame):
    out = preprocess_range(lab_frame.range, gamma=2.0)
    assert out.dtype == np.uint8
    assert (out[~lab_frame.valid] == 0).all()
    assert np.array_equal(out, gamma_correct(to_uint8(lab_frame.range), 2.0))
    assert np.array_equal(paper_preprocess(lab_frame.range, "range", gamma=2.0), out)


def test_paper_preprocessing_imports_neither_torch_nor_kornia():
    import subprocess
    import sys

    from tests.conftest import ROOT

    code = ("import sys, lidarenh.preprocess.paper; "
            "print(sorted(m for m in ('torch', 'kornia') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"
    from lidarenh.preprocess import ChannelNorm, pseudo_colour  # the package names still work

    assert callable(pseudo_colour) and ChannelNorm.for_channel("range").scale == 100.0
