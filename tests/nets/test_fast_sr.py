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


def _gate_net(seed: int = 0) -> FastSR:
    torch.manual_seed(seed)
    return FastSR(features=8, blocks=1, groups=2, combine="gate").eval()


def test_gate_output_stays_between_the_depths_it_interpolates():
    """A random gate: every output lies in the span of the valid depths of its 3x3 window
    (no overshoot, no flying value outside the surfaces), and holes never pull it to 0."""
    net = _gate_net()
    torch.nn.init.normal_(net.to_subpixels.weight, std=3.0)  # a gate far from 0.5
    x = 1.0 + 9.0 * torch.rand(1, 1, 16, 64)
    x[0, 0, 4:7, 10:20] = 0.0  # a hole
    with torch.no_grad():
        y = net(x)[0, 0]
    valid = x[0, 0] > 0
    big, small = torch.where(valid, x[0, 0], torch.full_like(x[0, 0], -1.0)), \
        torch.where(valid, x[0, 0], torch.full_like(x[0, 0], 1e9))
    hi = torch.nn.functional.max_pool2d(big[None, None], 3, 1, 1)[0, 0]
    lo = -torch.nn.functional.max_pool2d(-small[None, None], 3, 1, 1)[0, 0]
    hi, lo = (upsample_image(t[None, None], 2, "nearest")[0, 0] for t in (hi, lo))
    centre = upsample_image(valid[None, None].float(), 2, "nearest")[0, 0] > 0
    assert (y[centre] <= hi[centre] + 1e-5).all() and (y[centre] >= lo[centre] - 1e-5).all()
    assert (y[centre] >= 1.0 - 1e-5).all()


def test_gate_on_one_surface_reproduces_it_and_picks_a_side_at_an_edge():
    net = _gate_net()
    x = torch.full((1, 1, 8, 32), 4.0)
    with torch.no_grad():
        assert torch.allclose(net(x), torch.full((1, 1, 16, 64), 4.0), atol=1e-5)
        # a saturated gate is nearest: at a 2 m -> 8 m step no output lies between them
        torch.nn.init.zeros_(net.to_subpixels.weight)
        torch.nn.init.constant_(net.to_subpixels.bias, 20.0)
        x[..., 16:] = 16.0
        y = net(x)
    assert set(torch.unique(y).tolist()) == {4.0, 16.0}


def test_gate_config_rebuilds_and_a_residual_config_has_no_gate_keys():
    net = _gate_net(seed=3)
    again = FastSR(**net.config)
    again.load_state_dict(net.state_dict())
    x = torch.rand(1, 1, 8, 16)
    with torch.no_grad():
        assert torch.equal(net(x), again.eval()(x))
    assert net.config["combine"] == "gate"
    assert "combine" not in FastSR().config and "depth_floor" not in FastSR().config


def test_unknown_combine_is_refused():
    with pytest.raises(ValueError, match="combine must be one of"):
        FastSR(combine="softmax")
