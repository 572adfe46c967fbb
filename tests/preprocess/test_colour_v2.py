"""Colour spec version 2 on real scans: per-scan percentile-rank chroma that does not depend on
the sensor's gain, auto-exposed L, and version-1 spec dicts that still rebuild as they were."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest
import torch
from scipy.stats import spearmanr

from lidarenh.preprocess.colour import (
    SPECS,
    ColourSpec,
    auto_exposure,
    describe_spec,
    pseudo_colour,
    rank_contrast,
)
from tests.conftest import shared_path


@pytest.fixture(scope="module")
def lab_frame():
    from lidarenh.io.sources import open_recording

    return open_recording(shared_path("bags/os0-128-lab-2scans"))[0]


def _channels(frame, gain: dict[str, float] | None = None) -> dict:
    gain = gain or {}
    return {c: getattr(frame, c).astype(np.float32) * gain.get(c, 1.0)
            for c in ("range", "signal", "near_ir", "reflectivity")}


def test_rank_chroma_is_uniform_and_follows_the_channel(lab_frame):
    spec = SPECS["lab2"]
    pc = pseudo_colour(lab_frame, spec)
    valid = pc.valid.numpy()
    a = pc.chroma[0].numpy()[valid] * 128.0
    # every scan spans -chroma .. +chroma with a uniform spread: mean grey, quartiles at +-30
    assert abs(a.mean()) < 2.0
    assert np.percentile(a, 25) == pytest.approx(-spec.chroma / 2, abs=4.0)
    assert np.percentile(a, 75) == pytest.approx(spec.chroma / 2, abs=4.0)
    assert a.min() == pytest.approx(-spec.chroma) and a.max() == pytest.approx(spec.chroma)
    rho = spearmanr(a, lab_frame.near_ir[valid]).statistic
    assert rho > 0.999
    assert (pc.chroma[:, ~pc.valid] == 0).all()


def test_chroma_does_not_depend_on_the_sensor_gain(lab_frame):
    """A sensor with 3.7 x the near-IR gain, a third of the reflectivity scale and half the
    signal gives the same v2 target and (nearly) the same L."""
    plain = pseudo_colour(_channels(lab_frame), "lab2")
    other = pseudo_colour(_channels(lab_frame, {"near_ir": 3.7, "reflectivity": 0.33,
                                                "signal": 0.5}), "lab2")
    assert torch.allclose(plain.chroma, other.chroma, atol=2e-3)
    # the paper's L scales by a percentile: half the signal is (nearly) the same image
    diff = (plain.luminance - other.luminance).abs()[0][plain.valid]
    assert float(diff.mean()) < 0.01


def test_rank_contrast_ties_and_flat():
    image = np.array([[0.0, 5.0, 5.0, 9.0]], np.float32)
    valid = np.array([[False, True, True, True]])
    z = rank_contrast(image, valid)
    assert z[0, 0] == 0 and z[0, 3] == 1.0
    assert z[0, 1] == z[0, 2] == pytest.approx(-0.5)  # two equal values share rank 0.5 of 2
    assert not rank_contrast(np.ones((2, 2), np.float32), np.ones((2, 2), bool)).any()


def test_auto_exposure_maps_percentiles_to_the_unit_range(lab_frame):
    valid = lab_frame.valid
    lum = auto_exposure(lab_frame.signal, valid, (2.0, 98.0), 0.5)
    assert lum.dtype == np.float32 and lum.shape == lab_frame.signal.shape
    assert (lum[~valid] == 0).all() and 0 <= lum.min() and lum.max() <= 1
    assert np.mean(lum[valid] >= 1.0) == pytest.approx(0.02, abs=0.01)
    again = auto_exposure(lab_frame.signal * 4.0, valid, (2.0, 98.0), 0.5)
    assert np.allclose(lum, again, atol=1e-5)  # a gain changes nothing
    pc = pseudo_colour(lab_frame, "lab2-auto")
    assert np.allclose(pc.luminance[0].numpy(), lum, atol=1e-6)


def test_specs_are_settings_of_one_version(lab_frame):
    spec = SPECS["lab"]
    assert spec.version == 5 and spec.normalise == "mad"
    assert not torch.equal(pseudo_colour(lab_frame, spec).chroma,
                           pseudo_colour(lab_frame, "lab2").chroma)
    v2 = ColourSpec(**{**asdict(SPECS["lab2"]), "percentiles": [1, 99]})  # YAML gives lists
    assert v2.percentiles == (1.0, 99.0)
    assert "version 5" in describe_spec(v2) and "rank" in describe_spec(v2)
    assert "version 5" in describe_spec(spec) and "MAD" in describe_spec(spec)
    with pytest.raises(ValueError, match="normalise"):
        ColourSpec(normalise="zscore")
