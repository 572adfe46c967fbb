"""EdgeSR: outputs stay among the valid nearby LR depths, holes are never candidates; the
planar candidate follows a plane in inverse range and stays on its centre's surface."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from lidarenh.checkpoint import build_net, net_spec
from lidarenh.nets.edge_sr import EdgeSR
from lidarenh.nets.tiled import upsample_wrapped
from lidarenh.sensor.upsampled import native_positions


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
    # float32 sums of another order: on AVX-512 oneDNN picks other kernels for a narrower
    # tile (2.7e-5 on values ~0.3); a seam would be off by the size of the values
    torch.testing.assert_close(tiled, whole, atol=1e-4, rtol=1e-4)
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


# -- the planar candidate (plane=True) ------------------------------------------------------

PLANE_CHANNEL = 9  # head channel (per sub-pixel block) of the planar logit: K = 9 for 3x3


def _planar(tolerance: float = 0.1, **kwargs) -> EdgeSR:
    """A plane=True EdgeSR whose softmax gives the planar candidate all the weight."""
    net = EdgeSR(features=8, residual=0.0, plane=True, plane_tolerance=tolerance, **kwargs)
    with torch.no_grad():
        net.head.bias.view(-1, 4)[PLANE_CHANNEL] = 30.0  # exp(30): the other weights ~1e-13
    return net.eval()


def _inverse_plane(rows: torch.Tensor, cols: torch.Tensor, a: float, b: float, c: float):
    """Range (units of 100 m) of a plane 1/d = a + b*row + c*col at (rows, cols)."""
    return 1 / (a + b * rows.view(-1, 1) + c * cols.view(1, -1))


def _native(count: int) -> torch.Tensor:
    """Native positions of the 2*count new rows/columns of an x2 'area' model."""
    return torch.from_numpy(native_positions(count, 2, "area")).float()


def test_plane_in_inverse_range_is_followed_and_extended_past_the_last_return():
    # a slanted wall about 6-9 m away (1/d 11..17 per 100 m, ~1 % a pixel), its right part
    # missing: the new rays half a pixel past its last column and past the image's top row
    # are extrapolations along the wall
    h, w, edge = 10, 16, 12
    lr = _inverse_plane(torch.arange(h).float(), torch.arange(w).float(), 12.0, 0.10, 0.15)
    lr[:, edge:] = 0.0
    lr = lr[None, None]
    expected = _inverse_plane(_native(h), _native(w), 12.0, 0.10, 0.15)[None, None]
    with torch.no_grad():
        out = _planar()(lr)
    on = lr.repeat_interleave(2, 2).repeat_interleave(2, 3) > 0  # the points a user gets
    torch.testing.assert_close(out[on], expected[on], rtol=1e-5, atol=0)
    # the untrained convex model can only blend the last columns' ranges there (0.1-0.4 %
    # off at the last new column, up to 2 cm at 6 m); the planar one matches the wall
    with torch.no_grad():
        convex = EdgeSR(features=8, residual=0.0).eval()(lr)
    last = slice(2 * edge - 1, 2 * edge)
    assert ((convex - expected)[..., last].abs() / expected[..., last]).min() > 5e-4
    assert ((out - expected)[..., last].abs() / expected[..., last]).max() < 1e-5


def test_planar_candidate_does_not_blend_across_a_depth_edge():
    # a slanted foreground (5 m) before a slanted background (40 m): every window that
    # straddles the edge fits its centre's surface only, so each new ray lands on it exactly
    h, w = 12, 24
    rows, cols = torch.arange(h).float(), torch.arange(w).float()
    front = _inverse_plane(rows, cols, 20.0, 0.2, -0.15)
    back = _inverse_plane(rows, cols, 2.5, 0.01, 0.02)
    left = cols.view(1, -1) < 10 + rows.view(-1, 1) // 3  # a slanted silhouette
    lr = torch.where(left, front, back)[None, None]
    with torch.no_grad():
        out = _planar()(lr)
    up = lambda t: t.repeat_interleave(2, 0).repeat_interleave(2, 1)  # noqa: E731
    expected = torch.where(up(left), _inverse_plane(_native(h), _native(w), 20.0, 0.2, -0.15),
                           _inverse_plane(_native(h), _native(w), 2.5, 0.01, 0.02))
    torch.testing.assert_close(out[0, 0], expected, rtol=1e-5, atol=0)


def test_collinear_returns_give_the_centre_depth():
    # one row of returns (a cable, a beam on a far wall): no plane to fit, so the planar
    # candidate is the centre's own depth, not a slope guessed from one direction
    lr = torch.zeros(1, 1, 6, 16)
    lr[..., 3, :] = torch.linspace(0.05, 0.06, 16)
    with torch.no_grad():
        out = _planar()(lr)
    nearest = lr.repeat_interleave(2, 2).repeat_interleave(2, 3)
    torch.testing.assert_close(out[nearest > 0], nearest[nearest > 0], rtol=1e-6, atol=0)


def test_planar_model_is_tile_safe_and_starts_from_a_convex_checkpoint():
    convex = _randomised(EdgeSR(features=8, residual=0.0), seed=3)
    # the spec of a convex model is what older code wrote: no plane keys
    assert "plane" not in net_spec(convex)["init_args"]
    planar = EdgeSR(features=8, residual=0.0, plane=True, plane_prior=0.05).eval()
    planar.load_state_dict(convex.state_dict())  # same weights, same shapes (fine-tuning)
    with torch.no_grad():
        planar.head.weight.view(-1, 4, 8, 3, 3)[PLANE_CHANNEL + 1 :] = 0.0
        planar.head.weight.view(-1, 4, 8, 3, 3)[PLANE_CHANNEL] = 0.0  # as in a residual=0 run
        planar.head.bias.view(-1, 4)[PLANE_CHANNEL:] = 0.0
    x = torch.rand(1, 1, 16, 96) * 0.3 + 0.02
    x[..., 5:8, 40:50] = 0.0
    with torch.no_grad():
        torch.testing.assert_close(upsample_wrapped(planar, x, 2, tile_columns=32),
                                   upsample_wrapped(planar, x, 2))
    # on a smooth surface (neighbours ~1 % apart) a 5 % share for a candidate on it moves
    # the convex output by at most a few 0.1 %
    smooth = _inverse_plane(torch.arange(16).float(), torch.arange(96).float(), 12, 0.1, 0.05)
    with torch.no_grad():
        after, before = planar(smooth[None, None]), convex(smooth[None, None])
    change = (after - before).abs() / before
    assert 0 < change.max() < 2e-3
    again = build_net(net_spec(planar), "test")
    again.load_state_dict(planar.state_dict())
    with torch.no_grad():
        torch.testing.assert_close(again.eval()(x), planar(x))
    with pytest.raises(ValueError, match="plane"):
        EdgeSR(residual=0.01, plane=True)


@pytest.mark.slow
def test_planar_model_exports_to_onnx_with_parity(tmp_path):
    from lidarenh.checkpoint import inference_spec
    from lidarenh.export import PARITY_TOLERANCE, export_checkpoint
    from tests.export.models import RANGE_NORM, save_checkpoint

    net = _randomised(EdgeSR(features=8, residual=0.0, plane=True), seed=4)
    info = inference_spec("sr", net, "net.", channel="range", scale=2, scales=[2],
                          factors=[2, 2], normalization=RANGE_NORM, degradation="area")
    ckpt = save_checkpoint(net, info, tmp_path / "planar.ckpt")
    result = export_checkpoint(ckpt, "onnx", tmp_path / "onnx")  # a simulated OS0-128 scan
    assert result.card["parity"]["max_abs_diff"] <= PARITY_TOLERANCE
