"""Losses and image-quality metrics that ignore invalid (no-return) pixels.

Every function takes a prediction and a target of shape (B, C, H, W) float and a mask of the
same shape (or broadcastable, e.g. (B, 1, H, W)) of dtype bool, True where the target pixel is
valid. Values are in whatever unit the tensors are in (normalised units during training).
An image without any valid pixel contributes nothing (its per-image metric is NaN and the batch
reductions skip it).
"""

from __future__ import annotations

import kornia
import torch


def _per_image_mean(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """(B, C, H, W) values, mask -> (B,) mean over valid pixels (NaN where none are valid)."""
    mask = mask.expand_as(values).to(values.dtype)
    count = mask.flatten(1).sum(1)
    total = (values * mask).flatten(1).sum(1)
    return torch.where(count > 0, total / count.clamp_min(1), torch.full_like(total, torch.nan))


def masked_l1(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean absolute error over all valid pixels of the batch; scalar (0 when none are valid)."""
    mask = mask.expand_as(pred).to(pred.dtype)
    return ((pred - target).abs() * mask).sum() / mask.sum().clamp_min(1)


def masked_mae(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """(B,) mean absolute error of each image over its valid pixels."""
    return _per_image_mean((pred - target).abs(), mask)


def masked_mse(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """(B,) mean squared error of each image over its valid pixels (NaN where none are)."""
    return _per_image_mean((pred - target).square(), mask)


def masked_psnr(
    pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, data_range: float = 1.0
) -> torch.Tensor:
    """(B,) peak signal-to-noise ratio in dB of each image over its valid pixels.

    ``10 log10(data_range^2 / MSE)``; the MSE is floored at 1e-10 so identical images give a
    large finite number rather than inf.
    """
    mse = masked_mse(pred, target, mask)
    return 10.0 * torch.log10(data_range**2 / mse.clamp_min(1e-10))


def masked_ssim(
    pred: torch.Tensor,
    target: torch.Tensor,
    mask: torch.Tensor,
    data_range: float = 1.0,
    window_size: int = 11,
    min_window_valid: float = 0.5,
) -> torch.Tensor:
    """(B,) structural similarity (Gaussian 11x11 window, sigma 1.5) over valid pixels.

    The local means, variances and covariance are mask-normalised: windowed sums of
    ``mask * x`` (``mask * x * y``, ...) divided by the window's valid weight, so a hole
    contributes nothing rather than a patch of zeros both images share (zero-filling makes
    holes look like matching structure and raises SSIM the more holes there are). A pixel
    counts when it is valid and at least `min_window_valid` of its window's Gaussian weight
    falls on valid pixels. With an all-True mask this is kornia's SSIM (reflected borders,
    C1 = (0.01 L)^2, C2 = (0.03 L)^2) averaged over the image. NaN for an image with no
    pixel that counts.
    """
    m = mask.expand_as(pred).to(pred.dtype)
    kernel = kornia.filters.get_gaussian_kernel1d(
        window_size, 1.5, device=pred.device, dtype=pred.dtype
    )

    def window(x: torch.Tensor) -> torch.Tensor:
        return kornia.filters.filter2d_separable(x, kernel, kernel, border_type="reflect")

    weight = window(m)  # (B, C, H, W) valid share of each window, in [0, 1]
    safe = weight.clamp_min(1e-6)
    mu_p, mu_t = window(m * pred) / safe, window(m * target) / safe
    var_p = window(m * pred * pred) / safe - mu_p.square()
    var_t = window(m * target * target) / safe - mu_t.square()
    cov = window(m * pred * target) / safe - mu_p * mu_t
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    ssim_map = ((2 * mu_p * mu_t + c1) * (2 * cov + c2)) / (
        (mu_p.square() + mu_t.square() + c1) * (var_p + var_t + c2)
    )
    counted = mask.expand_as(pred) & (weight >= min_window_valid)
    return _per_image_mean(ssim_map, counted)


def masked_gradient_l1(
    pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor
) -> torch.Tensor:
    """Edge loss: L1 between horizontal and vertical finite differences; scalar.

    A difference counts only where both of its pixels are valid, so the edge of a hole is not
    an edge to learn.
    """
    mask = mask.expand_as(pred)
    loss = pred.new_zeros(())
    for dim in (-1, -2):
        both = mask.narrow(dim, 1, mask.shape[dim] - 1) & mask.narrow(dim, 0, mask.shape[dim] - 1)
        d_pred = pred.diff(dim=dim)
        d_target = target.diff(dim=dim)
        loss = loss + masked_l1(d_pred, d_target, both)
    return loss / 2


def nanmean(values: torch.Tensor) -> torch.Tensor:
    """Mean of the finite entries of `values` (0 when there are none)."""
    finite = values[torch.isfinite(values)]
    return finite.mean() if finite.numel() else values.new_zeros(())


def compute_over_ranks(metrics, strategy) -> dict[str, torch.Tensor]:
    """{name: value} of every torchmetrics Metric in `metrics` that some process updated.

    Each Metric's compute() reduces its states (sums and weights, or pixel-weighted sums)
    over all processes, so the value is the pooled one of the whole validation set, not a
    mean of per-rank means. Which metrics to compute is decided on the update counts summed
    over ranks, so every rank takes part in the same collectives (a rank that saw no batch
    would otherwise skip a gather the others wait in). Metrics are reset afterwards; a value
    that is NaN (no finite input anywhere) is left out.

    Args:
        metrics: mapping name -> Metric (e.g. an nn.ModuleDict of MeanMetric).
        strategy: the Trainer's strategy (``strategy.reduce(tensor, reduce_op="sum")``).
    """
    names = list(metrics.keys())
    if not names:
        return {}
    counts = torch.tensor([float(metrics[n].update_count) for n in names], dtype=torch.float64)
    counts = strategy.reduce(counts.to(strategy.root_device), reduce_op="sum").cpu()
    values = {}
    for name, count in zip(names, counts.tolist(), strict=True):
        if count > 0:
            value = metrics[name].compute()
            if not torch.isnan(value).any():
                values[name] = value
        metrics[name].reset()
    return values
