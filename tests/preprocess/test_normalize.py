"""ChannelNorm: documented constants, round trip, masks, dict round trip, module = function."""

import pytest
import torch

from lidarenh.errors import ConfigError
from lidarenh.preprocess.normalize import DEFAULT_NORMS, ChannelNorm, denormalize, normalize


def test_range_is_metres_over_max_range():
    norm = ChannelNorm.for_channel("range")
    x = torch.tensor([[0.0, 1.0, 50.0, 100.0, 150.0]])
    torch.testing.assert_close(norm(x), torch.tensor([[0.0, 0.01, 0.5, 1.0, 1.5]]))


def test_log_channels_map_scale_to_one():
    for channel in ("signal", "near_ir", "reflectivity"):
        norm = ChannelNorm.for_channel(channel)
        out = norm(torch.tensor([0.0, norm.scale]))
        torch.testing.assert_close(out, torch.tensor([0.0, 1.0]))


@pytest.mark.parametrize("channel", list(DEFAULT_NORMS))
def test_round_trip(channel):
    norm = ChannelNorm.for_channel(channel)
    x = torch.rand(2, 1, 8, 16, dtype=torch.float64) * norm.scale * 2
    torch.testing.assert_close(norm.inverse(norm(x)), x, rtol=1e-9, atol=1e-9)


def test_mask_zeroes_invalid_pixels_only():
    x = torch.tensor([[10.0, 20.0]])
    mask = torch.tensor([[True, False]])
    out = normalize(x, "log1p", 255.0, mask)
    assert out[0, 1] == 0 and out[0, 0] > 0
    assert denormalize(out, "log1p", 255.0, mask)[0, 1] == 0


def test_dict_round_trip_and_module_equals_function():
    norm = ChannelNorm.for_channel("signal", scale=1000.0)
    again = ChannelNorm.from_dict(norm.to_dict())
    assert again.to_dict() == {"channel": "signal", "transform": "log1p", "scale": 1000.0}
    x = torch.rand(4, 4) * 3000
    torch.testing.assert_close(again(x), normalize(x, "log1p", 1000.0))


def test_exceptions():
    with pytest.raises(ConfigError):
        ChannelNorm.for_channel("colour")
    with pytest.raises(ConfigError):
        ChannelNorm("range", "sqrt", 1.0)
    with pytest.raises(ConfigError):
        ChannelNorm("range", "linear", 0.0)


def test_exportable_inverse_is_as_precise_as_expm1():
    """denormalize(exportable=True) builds expm1 from exp and log (ONNX has no expm1) and
    keeps its float32 precision near 0, where exp(z) - 1 would lose it."""
    y = torch.cat([torch.zeros(1), torch.logspace(-9, 0.2, 400)])
    expm1 = denormalize(y, "log1p", 8192.0)
    got = denormalize(y, "log1p", 8192.0, exportable=True)
    assert got[0] == 0
    torch.testing.assert_close(got, expm1, rtol=3e-7, atol=0)
    assert ((torch.exp(y[1:] * 9.011) - 1) / expm1[1:] - 1).abs().max() > 1e-3  # the naive form
    linear = torch.rand(10)
    assert torch.equal(denormalize(linear, "linear", 100.0, exportable=True),
                       denormalize(linear, "linear", 100.0))
