"""PaperDomainCARN: a trainable CARN inside the paper's per-image 8-bit mapping."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import build_net, net_spec
from lidarenh.nets.paper_domain import PaperDomainCARN
from lidarenh.preprocess.paper import to_uint8


def photon_image(seed: int) -> torch.Tensor:
    """(1, 1, 16, 64) heavy-tailed photon counts with 20 % no-return pixels (0)."""
    gen = torch.Generator().manual_seed(seed)
    counts = torch.exp(torch.randn(1, 1, 16, 64, generator=gen) * 1.2 + 5.0)
    return counts * (torch.rand(1, 1, 16, 64, generator=gen) > 0.2)


def test_the_inner_cnn_sees_the_samplers_8bit_image_after_gamma():
    net = PaperDomainCARN(features=8, transform="linear", norm_scale=1.0).eval()
    seen = {}
    net.entry.register_forward_pre_hook(lambda m, args: seen.update(image=args[0]))
    sensor = photon_image(0)
    with torch.inference_mode():
        net(sensor)
    byte = to_uint8(sensor[0, 0].numpy()).astype(np.float64) / 255  # the sampler's own mapping
    linear = seen["image"][0, 0].numpy().astype(np.float64) ** 1.5  # gamma undone
    assert np.abs(linear - byte).max() <= 0.5 / 255 + 1e-6  # to_uint8 rounds to whole bytes
    assert np.abs(linear - byte).max() > 0  # ... and the network sees the unrounded values


def test_per_image_scale_and_bright_pixels_kept_in_sensor_units():
    """The mapping is per image: doubling a scan doubles the output; pixels above the 99th
    percentile keep their excess (nearest-upsampled), so a bright return is not clipped."""
    torch.manual_seed(0)
    net = PaperDomainCARN(features=8, transform="linear", norm_scale=1.0).eval()
    sensor = photon_image(1)
    sensor[0, 0, 5, 10] = 1e5  # a retro-reflector far above the 99th percentile
    with torch.inference_mode():
        out = net(sensor)
        doubled = net(2 * sensor)
    assert out.shape == (1, 1, 32, 128)
    assert torch.allclose(doubled, 2 * out, rtol=1e-4, atol=1e-3)
    assert out[0, 0, 10:12, 20:22].min() > 0.9e5


def test_rebuilds_from_its_config_and_refuses_other_channels():
    net = PaperDomainCARN(features=8, gamma=2.0)
    again = build_net(net_spec(net), "test.ckpt")
    assert isinstance(again, PaperDomainCARN) and again.config == net.config
    again.load_state_dict(net.state_dict())
    x = 0.9 + 0.2 * torch.rand(1, 1, 8, 32)
    with torch.inference_mode():
        assert torch.equal(net.eval()(x), again.eval()(x))
    with pytest.raises(ValueError, match="one channel"):
        PaperDomainCARN(in_channels=3)
    with pytest.raises(ValueError, match="percentile"):
        PaperDomainCARN(percentile=0)
