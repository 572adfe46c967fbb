"""EdgeSR: outputs stay among the valid nearby LR depths, holes are never candidates."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from lidarenh.checkpoint import build_net, net_spec
from lidarenh.nets.edge_sr import EdgeSR
from lidarenh.nets.tiled import upsample_wrapped


def _randomised(net: EdgeSR, seed: int = 0) -> EdgeSR:
    """Non-zero head weights, so the softmax is far from uniform (a trained net's regime)."""
    torch.manual_seed(seed)
    with torch.no_grad():
        for p in net.parameters():
            p.normal_(0, 0.3)
    return net.eval()


def _window_bounds(lr: torch.Tensor, factors: tuple[int, int]):
    """Min / max of the valid (non-zero) 3x3 LR neighbours of every HR pixel."""
    big = torch.where(lr > 0, lr, torch.full_like(lr, float("inf")))
    small = torch.where(lr > 0, lr, torch.full_like(lr, -float("inf")))
    lo = -F.max_pool2d(-F.pad(big, (1, 1, 1, 1), value=float("inf")), 3, 1)
    hi = F.max_pool2d(F.pad(small, (1, 1, 1, 1), value=-float("inf")), 3, 1)
    up = lambda t: t.repeat_interleave(factors[0], 2).repeat_interleave(factors[1], 3)  # noqa: E731
    return up(lo), up(hi)


@pytest.mark.parametrize(("scale", "column_scale"), [(2, None), (4, 1)])
def test_output_is_between_valid_neighbours(scale, column_scale):
    net = _randomised(EdgeSR(features=8, scale=scale, column_scale=column_scale, residual=0.0))
    # two surfaces (5 m and 40 m, in units of 100 m) with holes
    lr = torch.full((1, 1, 12, 40), 0.05)
    lr[..., :, 20:] = 0.40
    lr[..., 3:5, 8:11] = 0.0
    lr[..., 9, 30:] = 0.0
    with torch.no_grad():
        out = net(lr)
    sy, sx = net.factors
    assert out.shape == (1, 1, 12 * sy, 40 * sx)
    lo, hi = _window_bounds(lr, net.factors)
    has = torch.isfinite(lo)
    assert has.all()  # every window here has a valid neighbour
    assert (out >= lo - 1e-6).all() and (out <= hi + 1e-6).all()
    # away from the edge every window holds one surface: the output is exactly that depth
    # (a regressing CNN rings there; a blend of the 0-valued holes would pull it down)
    assert torch.allclose(out[..., : 8 * sx], torch.tensor(0.05))
    assert torch.allclose(out[..., 24 * sx :][out[..., 24 * sx :] > 0], torch.tensor(0.40))


def test_residual_is_bounded_and_holes_stay_empty():
    net = _randomised(EdgeSR(features=8, residual=0.01), seed=1)
    lr = torch.rand(2, 1, 10, 32) * 0.5 + 0.05
    lr[:, :, 2:7, 5:12] = 0.0  # a hole wider than the window
    with torch.no_grad():
        out = net(lr)
    lo, hi = _window_bounds(lr, net.factors)
    valid = torch.isfinite(lo)
    assert (out[valid] >= lo[valid] * 0.99 - 1e-6).all()
    assert (out[valid] <= hi[valid] * 1.01 + 1e-6).all()
    assert (out[~valid] == 0).all()  # nothing to choose from: no return, not an invented depth
    assert (~valid).any()


def test_column_tiles_equal_whole_scan_and_rebuild_from_spec():
    net = _randomised(EdgeSR(features=8), seed=2)
    x = torch.rand(1, 1, 16, 96) * 0.3 + 0.02
    with torch.no_grad():
        whole = upsample_wrapped(net, x, 2)
        tiled = upsample_wrapped(net, x, 2, tile_columns=32)
    torch.testing.assert_close(tiled, whole)
    again = build_net(net_spec(net), "test")
    again.load_state_dict(net.state_dict())
    with torch.no_grad():
        torch.testing.assert_close(again.eval()(x), net(x))


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="window"):
        EdgeSR(window=(2, 3))
    with pytest.raises(ValueError, match="in_channels"):
        EdgeSR(in_channels=3)
    with pytest.raises(ValueError, match="residual"):
        EdgeSR(residual=1.5)


def test_untrained_is_bilinear_that_skips_holes():
    net = EdgeSR(features=8, residual=0.0).eval()
    x = torch.linspace(0.1, 0.5, 16).view(1, 1, 1, 16).repeat(1, 1, 8, 1)
    with torch.no_grad():
        out = net(x)
    bilinear = F.interpolate(x, scale_factor=2, mode="bilinear", align_corners=False)
    torch.testing.assert_close(out[..., 2:-2, 2:-2], bilinear[..., 2:-2, 2:-2], atol=2e-4, rtol=0)
    x[..., 4, 8] = 0.0  # a hole: its neighbours keep their own depths, not a blend with 0
    with torch.no_grad():
        out = net(x)
    # the new pixels around the hole stay within their valid neighbours' depths (LR columns
    # 6..10: 0.26..0.37); bilinear interpolation with the 0 would give about 0.13 there
    assert out[..., 6:12, 14:20].min() > 0.26
