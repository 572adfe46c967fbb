"""Pseudo-colour targets from real Ouster scans: both specs, fallback luminance, round trips."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from kornia.color import rgb_to_lab
from scipy.stats import spearmanr

from lidarenh.errors import LidarEnhError
from lidarenh.preprocess.colour import (
    AB_UNIT,
    SPECS,
    ColourSpec,
    colourfulness,
    compose_rgb,
    pseudo_colour,
    robust_contrast,
)
from lidarenh.preprocess.paper import preprocess_signal
from tests.conftest import shared_path


def _open(relative):
    from lidarenh.io.ouster.pcap_osf import open_ouster

    return open_ouster(shared_path(relative))


@pytest.fixture(scope="module")
def lab_frame():
    return _open("ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf")[1]


@pytest.fixture(scope="module")
def city_frame():
    return _open("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf")[0]


@pytest.mark.parametrize("spec", sorted(SPECS))
def test_cardinality_and_ranges(lab_frame, spec):
    pc = pseudo_colour(lab_frame, spec)
    h, w = lab_frame.shape
    assert pc.luminance.shape == (1, h, w) and pc.chroma.shape == (2, h, w)
    assert pc.valid.shape == (h, w) and pc.valid.dtype == torch.bool
    assert pc.luminance_channel == "signal"
    assert 0 <= pc.luminance.min() and pc.luminance.max() <= 1
    assert pc.chroma.abs().max() <= 1
    assert (pc.chroma[:, ~pc.valid] == 0).all()
    # A real scan has colour: both chroma channels vary over the valid pixels.
    assert (pc.chroma[:, pc.valid].std(dim=1) > 0.02).all()
    assert colourfulness(pc.rgb[None], pc.valid[None]).item() > 10


def test_lab_spec_definition(lab_frame):
    """L is the paper-preprocessed signal, a follows near-IR, b follows reflectivity."""
    spec = SPECS["lab"]
    pc = pseudo_colour(lab_frame, spec)
    valid = lab_frame.valid
    lum = preprocess_signal(lab_frame.signal, valid) / 255.0
    assert np.allclose(pc.luminance[0].numpy(), lum, atol=1e-6)
    z = robust_contrast(lab_frame.reflectivity, valid)
    b = spec.chroma * np.tanh(z / spec.softness) / AB_UNIT
    assert np.allclose(pc.chroma[1].numpy(), b, atol=1e-6)
    # a is a monotonic function of the scan's near-IR: rank correlation 1.
    rho = spearmanr(pc.chroma[0].numpy()[valid], lab_frame.near_ir[valid]).statistic
    assert rho > 0.999


def test_rgb_spec_chroma_is_composite_chroma(lab_frame):
    pc = pseudo_colour(lab_frame, "rgb")
    valid = lab_frame.valid
    order = ("signal", "near_ir", "reflectivity")
    composite = np.stack([preprocess_signal(getattr(lab_frame, c), valid) for c in order]) / 255.0
    lab = rgb_to_lab(torch.from_numpy(composite.astype(np.float32)))
    assert torch.allclose(pc.chroma, lab[1:] / AB_UNIT * pc.valid, atol=1e-5)


def test_round_trip_keeps_luminance(lab_frame):
    pc = pseudo_colour(lab_frame, "lab")
    lab = rgb_to_lab(compose_rgb(pc.luminance, pc.chroma))
    # In-gamut colours (mid luminance, moderate chroma) round-trip through sRGB.
    mid = (pc.luminance[0] > 0.3) & (pc.luminance[0] < 0.7)
    inside = pc.valid & mid & (pc.chroma.abs().amax(0) < 0.1)
    assert inside.sum() > 1000
    assert (lab[0][inside] - 100 * pc.luminance[0][inside]).abs().max() < 0.5


def test_city_scan_without_signal_uses_reflectivity(city_frame):
    assert city_frame.signal is None
    pc = pseudo_colour(city_frame, "lab")
    assert pc.luminance_channel == "reflectivity"
    lum = preprocess_signal(city_frame.reflectivity, city_frame.valid) / 255.0
    assert np.allclose(pc.luminance[0].numpy(), lum, atol=1e-6)
    with pytest.raises(LidarEnhError, match="signal"):
        pseudo_colour(city_frame, ColourSpec(fallback_luminance=None))


def test_mapping_input_and_missing_channel(lab_frame):
    channels = {"signal": lab_frame.signal, "near_ir": lab_frame.near_ir,
                "reflectivity": lab_frame.reflectivity, "range": lab_frame.range}
    a, b = pseudo_colour(channels), pseudo_colour(lab_frame)
    assert torch.equal(a.chroma, b.chroma) and torch.equal(a.luminance, b.luminance)
    del channels["near_ir"]
    with pytest.raises(LidarEnhError, match="near_ir"):
        pseudo_colour(channels)


def test_colourfulness_grey_is_zero():
    grey = torch.rand(2, 1, 8, 8).expand(2, 3, 8, 8)
    assert torch.allclose(colourfulness(grey), torch.zeros(2), atol=1e-4)
    with pytest.raises(ValueError):
        colourfulness(torch.rand(3, 8, 8))
