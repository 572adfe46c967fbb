"""Colorizer rank_input: the network sees each return's rank within its image."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.nets.colorizer import RANK_FLOOR, Colorizer, luminance_ranks
from lidarenh.preprocess.colour import rank_contrast
from lidarenh.preprocess.paper import preprocess_signal


def _real_luminance(shared):
    """(1, 1, H, W) the lab bag's signal as the sampler sees it (uint8 / 255)."""
    from lidarenh.io.sources import open_recording

    frame = open_recording(shared("bags/os0-128-lab-2scans"))[0]
    image = preprocess_signal(frame.signal, frame.valid)
    return torch.from_numpy(image.astype(np.float32) / 255.0)[None, None], frame


def test_ranks_are_the_scans_percentile_ranks(data_path):
    lum, frame = _real_luminance(data_path)
    ranks = luminance_ranks(lum)[0, 0].numpy()
    lit = lum[0, 0].numpy() > 0
    assert (ranks[~lit] == 0).all() and (ranks[lit] >= RANK_FLOOR).all()
    # the same ranks as the colour target's rank_contrast, on [RANK_FLOOR, 1] instead of [-1, 1]
    expected = rank_contrast(lum[0, 0].numpy(), lit)[lit]
    got = 2 * (ranks[lit] - RANK_FLOOR) / (1 - RANK_FLOOR) - 1
    assert np.abs(got - expected).max() < 1e-5
    assert abs(float(np.mean(got))) < 0.02  # ranks are spread evenly


def test_ranks_ignore_any_increasing_change_of_the_levels(data_path):
    lum, _ = _real_luminance(data_path)
    levels = (lum * 255).round().long()
    used = torch.unique(levels[levels > 0])
    # another exposure: the same levels in the same order, packed at the top of the 8 bits
    table = torch.zeros(256)
    table[used] = (256 - used.numel() + torch.arange(used.numel())).float() / 255
    other = table[levels]
    assert not torch.allclose(other, lum)
    assert torch.equal(luminance_ranks(other), luminance_ranks(lum))
    darker = torch.where(levels > 0, torch.clamp((levels // 4).float(), min=1) / 255, 0.0)
    # merging levels (a quarter of the gain on 8 bits) changes ranks only where levels merged
    assert not torch.equal(luminance_ranks(darker), luminance_ranks(lum))


def test_rank_input_network_is_gain_invariant_and_rebuilds(data_path):
    torch.manual_seed(0)
    net = Colorizer.from_preset("tiny", rank_input=True).eval()
    lum, _ = _real_luminance(data_path)
    lum = lum[..., :64, :256]
    darker = torch.where(lum > 0, (lum * 0.5 * 255).round().clamp(min=1) / 255, 0.0)
    with torch.inference_mode():
        same_levels = torch.unique(lum).numel() == torch.unique(darker).numel()
        out, out_dark = net(lum), net(darker)
    if same_levels:  # halving merges no level: the ranks and so the output are the same
        assert torch.allclose(out, out_dark, atol=1e-6)
    rebuilt = Colorizer(**net.config)
    assert rebuilt.config["rank_input"] is True
    assert "rank_input" not in Colorizer.from_preset("tiny").config  # older specs unchanged


def test_rank_input_exports_to_onnx(tmp_path):
    ort = pytest.importorskip("onnxruntime")
    from lidarenh.export import _write_model
    from lidarenh.nets.colorizer import remove_spectral_norm

    torch.manual_seed(0)
    net = remove_spectral_norm(Colorizer.from_preset("tiny", rank_input=True).eval())
    x = (torch.rand(1, 1, 32, 256) * 255).round() / 255
    x[x < 0.3] = 0
    path = tmp_path / "c.onnx"
    _write_model(net, x, "onnx", path)  # as `lidarenh export` writes it
    other = (torch.rand(1, 1, 64, 512) * 255).round() / 255
    other[other < 0.3] = 0
    got = ort.InferenceSession(str(path)).run(None, {"input": other.numpy()})[0]
    with torch.inference_mode():
        assert np.abs(got - net(other).numpy()).max() < 1e-5


def test_rank_input_needs_one_channel():
    with pytest.raises(ValueError, match="rank_input"):
        Colorizer(in_channels=2, rank_input=True)
