"""Masked SSIM: holes neither help nor hurt; an all-valid mask gives kornia's SSIM."""

from __future__ import annotations

import kornia
import pytest
import torch

from lidarenh.training.metrics import masked_ssim


def scene(height: int = 64, width: int = 256) -> torch.Tensor:
    """(2, 1, H, W) float32 smooth target image in [0.2, 0.8] (a range-like texture)."""
    yy, xx = torch.meshgrid(torch.linspace(0, 1, height), torch.linspace(0, 1, width),
                            indexing="ij")
    image = 0.5 + 0.3 * torch.sin(12 * xx) * torch.cos(5 * yy)
    return torch.stack([image, image.flip(-1)])[:, None]


def degraded(target: torch.Tensor, sigma: float, seed: int = 0) -> torch.Tensor:
    noise = torch.randn(target.shape, generator=torch.Generator().manual_seed(seed))
    return target + sigma * noise


def dropouts(shape, fraction: float, seed: int = 1) -> torch.Tensor:
    """bool mask with `fraction` of the pixels invalid at random (lidar no-returns)."""
    return torch.rand(shape, generator=torch.Generator().manual_seed(seed)) >= fraction


def test_all_valid_mask_equals_plain_ssim():
    target = scene()
    pred = degraded(target, 0.05)
    plain = kornia.metrics.ssim(pred, target, 11, max_val=1.0).mean((1, 2, 3))
    ours = masked_ssim(pred, target, torch.ones_like(target, dtype=torch.bool))
    torch.testing.assert_close(ours, plain, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("fraction", [0.1, 0.2, 0.4, 0.6])
def test_more_holes_do_not_raise_the_ssim_of_a_degraded_image(fraction):
    # Zero-filling holes in both images made them look like shared structure: this image
    # scored 0.42 without holes and 0.92 / 0.96 / 0.98 / 0.99 with 10 / 20 / 40 / 60 % holes.
    target = scene()
    pred = degraded(target, 0.05)
    whole = masked_ssim(pred, target, torch.ones_like(target, dtype=torch.bool))
    holed = masked_ssim(pred, target, dropouts(target.shape, fraction))
    assert (holed <= whole + 0.02).all(), (fraction, holed, whole)
    assert (holed >= whole - 0.02).all(), (fraction, holed, whole)  # nor punish them


def test_a_hole_block_scores_like_the_rest_of_the_image():
    target, pred = scene(), degraded(scene(), 0.05)
    mask = torch.ones_like(target, dtype=torch.bool)
    mask[..., 20:44, 100:160] = False  # one large occlusion
    pred_in_hole = pred.clone()
    pred_in_hole[~mask] = 7.0  # whatever the network puts where there is no return
    whole = masked_ssim(pred, target, torch.ones_like(mask))
    torch.testing.assert_close(masked_ssim(pred_in_hole, target, mask), whole, atol=0.02,
                               rtol=0)


def test_ssim_still_ranks_degradations_and_skips_images_without_valid_windows():
    target = scene()
    mask = dropouts(target.shape, 0.3)
    scores = [masked_ssim(degraded(target, s), target, mask) for s in (0.0, 0.02, 0.05, 0.1)]
    assert torch.allclose(scores[0], torch.ones(2), atol=1e-4)
    assert all((a > b).all() for a, b in zip(scores[:-1], scores[1:], strict=True))
    sparse = dropouts(target.shape, 0.9)  # almost no window is half valid
    sparse[1] = False  # the second image has no return at all
    out = masked_ssim(degraded(target, 0.05), target, sparse)
    assert torch.isfinite(out[0]) and torch.isnan(out[1])
