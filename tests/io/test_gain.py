"""`PATH?signal_gain=G` rescales a recording's signal for every consumer; the gain measured on
some scans of KITTI-raw brings the others into the reference signal model's training range."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lidarenh.checkpoint import load_checkpoint
from lidarenh.data.store import channel_valid
from lidarenh.data.value_stats import p99_span
from lidarenh.errors import ConfigError
from lidarenh.io.gain import measured_gain
from lidarenh.io.sources import open_recording
from lidarenh.sampling.units import unit_mismatch
from tests.conftest import shared_path

KITTI = "spinning/kitti-raw-intensity/clouds"
REFERENCE = Path(__file__).resolve().parents[2] / "checkpoints" / "reference"


def test_gain_scales_the_signal_and_nothing_else():
    kitti = shared_path(KITTI)
    plain = open_recording(kitti)[3]
    scaled_rec = open_recording(f"{kitti}?signal_gain=250")
    scaled = scaled_rec[3]
    assert np.array_equal(scaled.signal, (plain.signal * np.float32(250)).astype(np.float32))
    assert np.array_equal(scaled.range, plain.range)
    assert np.array_equal(scaled.point_index, plain.point_index)
    assert len(scaled_rec) == len(open_recording(kitti))
    assert "x250" in scaled_rec.describe()["signal_gain"]
    assert np.array_equal(next(iter(scaled_rec)).signal, scaled_rec[0].signal)


def test_scans_query_holds_only_those_scans():
    kitti = shared_path(KITTI)
    part = open_recording(f"{kitti}?scans=11-21")
    assert len(part) == 11


@pytest.mark.parametrize("value", ["0", "-3", "abc", "nan"])
def test_a_bad_gain_is_one_sentence(value):
    kitti = shared_path(KITTI)
    with pytest.raises(ConfigError, match="signal_gain must be a positive number"):
        open_recording(f"{kitti}?signal_gain={value}")


def test_gain_fitted_on_some_scans_clears_the_unit_mismatch_of_the_others():
    kitti = shared_path(KITTI)
    _, info, _ = load_checkpoint(str(REFERENCE / "sr-signal-x2-fast.ckpt"), expected_kind="sr")
    lo, hi = p99_span(info["value_statistics"], "signal")
    rec = open_recording(kitti)
    gain = measured_gain([rec[i] for i in range(0, 11)], float(np.sqrt(lo * hi)))
    assert 1000 < gain < 100000  # remission in [0, 1] against photon counts
    first = rec[0]
    text = unit_mismatch(info, first.channel("signal"), channel_valid(first, "signal"))
    assert "signal_gain=" in text  # the sentence says which gain would fit
    scaled = open_recording(f"{kitti}?signal_gain={gain:.4g}")
    for i in range(11, len(scaled)):  # scans the gain was not measured on
        frame = scaled[i]
        assert unit_mismatch(info, frame.channel("signal"), channel_valid(frame, "signal")) is None
