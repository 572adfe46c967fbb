"""ScanNormalized: gain equivariance, holes, checkpoint round trip, ONNX parity, the unit check.

The inner network is the shipped signal FastSR (real weights), the images real scans: BALM
photon counts and KITTI-raw remission in [0, 1]; without ../shared the real-data tests skip.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import inference_spec, load_checkpoint
from lidarenh.data.store import channel_valid
from lidarenh.data.value_stats import (
    channel_statistics,
    scan_sample,
    training_statistics,
    value_statistics,
)
from lidarenh.io.sources import open_recording
from lidarenh.nets.fast_sr import FastSR
from lidarenh.nets.scan_norm import ScanNormalized, scan_level
from lidarenh.preprocess.normalize import denormalize, normalize
from lidarenh.sampling.enhance import load_super_resolver
from lidarenh.sampling.units import unit_mismatch
from tests.conftest import ROOT, shared_path
from tests.export.models import SIGNAL_NORM, save_checkpoint

REFERENCE = ROOT / "checkpoints" / "reference" / "sr-signal-x2-fast.ckpt"
KITTI = "spinning/kitti-raw-intensity/clouds"
NORM = ("log1p", 8192.0)


def _scan(relative: str, index: int) -> tuple[torch.Tensor, torch.Tensor]:
    """((1, 1, H, W) signal in sensor units with invalid pixels 0, (1, 1, H, W) bool valid)."""
    frame = open_recording(shared_path(relative))[index]
    valid = torch.from_numpy(channel_valid(frame, "signal"))[None, None]
    return torch.from_numpy(frame.signal.astype(np.float32))[None, None] * valid, valid


@pytest.fixture(scope="module")
def balm():
    return _scan("real/balm-os0-64-70scans", 60)


@pytest.fixture(scope="module")
def kitti():
    return _scan(KITTI, 11)


@pytest.fixture(scope="module")
def wrapped() -> ScanNormalized:
    """The shipped signal FastSR inside ScanNormalized (reference: the TIERS level)."""
    net, _, _ = load_checkpoint(REFERENCE, expected_kind="sr")
    return ScanNormalized(net, *NORM, reference=23000.0).eval()


def _sensor_out(model, sensor: torch.Tensor) -> torch.Tensor:
    """`model` applied to sensor units, its output back in sensor units."""
    with torch.no_grad():
        return denormalize(model(normalize(sensor, *NORM)), *NORM)


@pytest.mark.parametrize("gain", [1e-3, 1.0, 300.0])
def test_output_follows_any_gain_of_the_input(wrapped, balm, gain):
    image, _ = balm
    base = _sensor_out(wrapped, image)
    scaled = _sensor_out(wrapped, image * gain)
    assert torch.allclose(scaled, base * gain, rtol=2e-5, atol=1e-6 * gain * float(base.max()))


def test_the_plain_network_does_not_follow_a_gain(wrapped, balm):
    """What the wrapper is for: unwrapped, the same weights answer a 1e-3 gain off by far."""
    image, _ = balm
    plain = wrapped.net
    base, scaled = _sensor_out(plain, image), _sensor_out(plain, image * 1e-3)
    assert (scaled - base * 1e-3).abs().max() > 0.1 * float(base.max()) * 1e-3


def test_holes_stay_zero_and_do_not_move_the_level(balm):
    image, valid = balm
    seen = []
    spy = FastSR(8, 1, 2)
    spy.register_forward_pre_hook(lambda _, args: seen.append(args[0]))
    model = ScanNormalized(spy, *NORM, reference=23000.0).eval()
    _sensor_out(model, image)
    inner = seen[0]
    assert (inner[~valid] == 0).all() and (inner[valid] > 0).all()
    level = scan_level(image)
    expected = np.exp(np.log(image[valid].double().numpy()).mean())
    assert float(level) == pytest.approx(expected, rel=1e-4)
    # the brought-to level: the inner image's own level is the reference
    assert float(scan_level(denormalize(inner, *NORM))) == pytest.approx(23000.0, rel=1e-3)


def test_an_image_without_returns_stays_finite(wrapped):
    out = wrapped(torch.zeros(2, 1, 8, 16))
    assert out.shape == (2, 1, 16, 32) and torch.isfinite(out).all()


def test_level_exception_names_the_choices():
    with pytest.raises(ValueError, match="geometric_mean"):
        ScanNormalized(FastSR(8, 1, 2), level="median")
    with pytest.raises(ValueError, match="positive"):
        ScanNormalized(FastSR(8, 1, 2), reference=0.0)


def _checkpoint(net, path: Path, *, scale_invariant: bool, stats: dict | None = None) -> Path:
    """An SR checkpoint of `net` as SRModule writes it, with `stats`' value statistics."""
    info = inference_spec("sr", net, "net.", channel="signal", scale=2, scales=[2],
                          factors=[2, 2], normalization=SIGNAL_NORM, degradation="area",
                          data={"sources": ["BALM"]})
    if stats is not None:
        info.update(training_statistics(_StatsModule(stats), scale_invariant))
    return save_checkpoint(net, info, path)


class _StatsModule:
    """The part of a set-up datamodule that training_statistics reads."""

    stores = ("a store",)

    def __init__(self, stats: dict):
        self._stats = stats

    def training_statistics(self) -> dict:
        return self._stats


def test_checkpoint_round_trip_through_the_sampler_loader(wrapped, balm, tmp_path):
    path = _checkpoint(wrapped, tmp_path / "wrapped.ckpt", scale_invariant=True)
    resolver = load_super_resolver(path)
    assert isinstance(resolver.net, ScanNormalized) and isinstance(resolver.net.net, FastSR)
    assert resolver.net.config == wrapped.config and resolver.net.factors == (2, 2)
    x = normalize(balm[0], *NORM)
    with torch.no_grad():
        assert torch.equal(resolver.net(x), wrapped(x))


def test_onnx_export_matches_torch_on_remission(wrapped, kitti, tmp_path):
    """Exported (the lidarenh export path), on KITTI-raw remission: the graph denormalises
    and measures the level itself, and agrees with torch."""
    import onnxruntime as ort

    from lidarenh.export import export_checkpoint

    path = _checkpoint(wrapped, tmp_path / "wrapped.ckpt", scale_invariant=True)
    result = export_checkpoint(path, "onnx", tmp_path / "onnx")
    x = normalize(kitti[0][..., :256], *NORM)  # (1, 1, 64, 256)
    session = ort.InferenceSession(str(result.out / "model.onnx"))
    (got,) = session.run(None, {"input": x.numpy()})
    with torch.no_grad():
        expected = wrapped(x).numpy()
    assert got.shape == (1, 1, 128, 512)
    assert np.abs(got - expected).max() < 1e-5


def _statistics(image: torch.Tensor, valid: torch.Tensor) -> dict:
    """The value statistics of a model trained on this one scan."""
    sample = scan_sample(image[0, 0].numpy(), valid[0, 0].numpy())
    return value_statistics({"signal": channel_statistics([("balm", sample)])}, SIGNAL_NORM)


@pytest.mark.parametrize("scale_invariant", [True, False])
def test_the_unit_check_never_refuses_a_scan_normalised_model(wrapped, balm, kitti, tmp_path,
                                                              scale_invariant):
    """KITTI remission lies 100s of times below BALM's photon counts: a plain checkpoint is
    refused, a scan-normalised one (its statistics marked scale-invariant) is not."""
    net = wrapped if scale_invariant else wrapped.net
    path = _checkpoint(net, tmp_path / "model.ckpt", scale_invariant=scale_invariant,
                       stats=_statistics(*balm))
    info = load_checkpoint(path)[1]
    assert info["value_statistics"]["scale_invariant"] is scale_invariant
    image, valid = kitti
    text = unit_mismatch(info, image[0, 0].numpy(), valid[0, 0].numpy())
    assert (text is None) is scale_invariant
    if text:
        assert "unit mismatch" in text and "times below" in text
