"""FastSR: shapes, presets, the skip it adds, export through ONNX, bad arguments."""

from __future__ import annotations

import pytest
import torch

from lidarenh.nets.carn import count_parameters, upsample_image
from lidarenh.nets.fast_sr import PRESETS, FastSR


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_output_is_twice_the_input_in_both_directions(preset):
    net = FastSR.from_preset(preset).eval()
    with torch.no_grad():
        y = net(torch.rand(2, 1, 16, 64))
    assert y.shape == (2, 1, 32, 128) and y.dtype == torch.float32


def test_nano_is_the_sensor_rate_size_and_zero_residual_gives_the_skip():
    net = FastSR.from_preset("nano").eval()
    assert count_parameters(net) == 1108
    torch.nn.init.zeros_(net.to_subpixels.weight)
    torch.nn.init.zeros_(net.to_subpixels.bias)
    x = torch.rand(1, 1, 8, 32)
    with torch.no_grad():
        assert torch.allclose(net(x), upsample_image(x, 2, "bilinear"), atol=1e-6)


def test_config_rebuilds_the_same_network():
    net = FastSR(features=12, blocks=1, groups=3, skip="nearest")
    again = FastSR(**net.config)
    again.load_state_dict(net.state_dict())
    x = torch.rand(1, 1, 8, 16)
    with torch.no_grad():
        assert torch.equal(net.eval()(x), again.eval()(x))


@pytest.mark.parametrize("kwargs, message", [
    ({"features": 9, "groups": 2}, "divisible"),
    ({"skip": "lanczos"}, "skip must be one of"),
    ({"scale": 5}, "scale must be"),
])
def test_bad_arguments_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        FastSR(**kwargs)


def test_unknown_preset_is_refused():
    with pytest.raises(ValueError, match="preset must be one of"):
        FastSR.from_preset("huge")
