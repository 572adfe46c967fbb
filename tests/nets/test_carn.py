"""CARN / CARN-M: parameter counts of the reference configuration, shapes, weight sharing."""

from __future__ import annotations

import pytest
import torch

from lidarenh.nets.carn import (
    CARN,
    CARNM,
    REFERENCE_RGB_MEAN,
    count_parameters,
    upsample_image,
)


def test_reference_parameter_counts():
    # 3 channels, 64 features, x2/x3/x4 branches, frozen mean shift: the reference code's counts
    carn = CARN(in_channels=3, features=64, scale=0, mean_shift=REFERENCE_RGB_MEAN)
    carn_m = CARNM(in_channels=3, features=64, scale=0, groups=4, mean_shift=REFERENCE_RGB_MEAN)
    assert count_parameters(carn) == 1_591_939
    assert count_parameters(carn_m) == 414_787


def test_lidar_preset_is_single_channel_x2():
    net = CARN()
    out = net(torch.rand(2, 1, 16, 32))
    assert out.shape == (2, 1, 32, 64)
    # a single-scale network has one upsampler branch only, so fewer parameters than multi-scale
    assert count_parameters(net) < count_parameters(CARN(scale=0))


@pytest.mark.parametrize("cls", [CARN, CARNM])
@pytest.mark.parametrize("scale", [2, 3, 4])
def test_shapes_each_scale(cls, scale):
    x = torch.rand(2, 1, 6, 10)
    single = cls(in_channels=1, features=8, scale=scale, groups=2)
    multi = cls(in_channels=1, features=8, scale=0, groups=2)
    assert single(x).shape == (2, 1, 6 * scale, 10 * scale)
    assert multi(x, scale).shape == (2, 1, 6 * scale, 10 * scale)


def test_scale_errors():
    with pytest.raises(ValueError, match="needs a scale"):
        CARN(features=8, scale=0)(torch.rand(1, 1, 4, 4))
    with pytest.raises(ValueError, match="not 3"):
        CARN(features=8, scale=2)(torch.rand(1, 1, 4, 4), 3)
    with pytest.raises(ValueError, match="scale must be"):
        CARN(scale=5)
    with pytest.raises(ValueError, match="divisible"):
        CARNM(features=10, groups=4)


def test_carn_m_shares_unit_weights_within_a_block():
    net = CARNM(features=8, groups=2)
    block = net.body.units[0]
    assert len(block.units) == 1  # one residual-E unit run three times
    # changing the shared unit changes every step of the block
    x = torch.rand(1, 8, 5, 5)
    before = block(x)
    with torch.no_grad():
        block.units[0].body[2].weight.mul_(2.0)
    assert not torch.allclose(before, block(x))


def test_mean_shift_is_frozen_and_restored():
    net = CARN(in_channels=3, features=8, mean_shift=REFERENCE_RGB_MEAN)
    assert "mean" not in net.state_dict()  # rebuilt from the config, not learned
    assert torch.allclose(net.mean.flatten(), torch.tensor(REFERENCE_RGB_MEAN))


def test_bicubic_skip_starts_close_to_bicubic():
    # with the skip, a network whose exit convolution is zero is exactly bicubic upsampling
    net = CARN(features=8, skip="bicubic")
    torch.nn.init.zeros_(net.exit.weight)
    torch.nn.init.zeros_(net.exit.bias)
    x = torch.rand(1, 1, 8, 12)
    assert torch.allclose(net(x), upsample_image(x, 2, "bicubic"))


def test_rebuild_from_config_round_trip():
    net = CARNM(features=8, groups=2, scale=3)
    copy = CARNM(**net.config)
    copy.load_state_dict(net.state_dict())
    x = torch.rand(1, 1, 5, 7)
    assert torch.equal(net(x), copy(x))


@pytest.mark.parametrize("cls", [CARN, CARNM])
def test_beams_upsampling_rows_only(cls):
    # a model for the `beams` degradation: 2x the rows (beams), every column kept
    net = cls(features=8, groups=2, scale=2, column_scale=1, skip="bicubic")
    assert net.factors == (2, 1)
    assert net(torch.rand(2, 1, 8, 32)).shape == (2, 1, 16, 32)
    with pytest.raises(ValueError, match="column_scale"):
        cls(scale=0, column_scale=1)


def test_anisotropic_shuffle_places_subpixels():
    # the (2, 1) shuffle puts channel group i of LR pixel (r, c) at HR pixel (2r + i, c)
    from lidarenh.nets.carn import AnisotropicUpsampler

    up = AnisotropicUpsampler(features=1, factors=(2, 1))
    x = torch.arange(2 * 3 * 4, dtype=torch.float32).view(1, 2, 3, 4)  # as if after expand
    up.expand = torch.nn.Identity()
    y = up(x)
    assert y.shape == (1, 1, 6, 4)
    assert torch.equal(y[0, 0, 0::2], x[0, 0]) and torch.equal(y[0, 0, 1::2], x[0, 1])
