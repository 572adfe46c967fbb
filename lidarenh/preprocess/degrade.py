"""Make a low-resolution lidar image from a real one, with validity, for self-supervised SR.

Three degradations, each for scale k in {2, 3, 4}:

* ``area``: masked k x k mean. Each LR pixel is the mean of the VALID pixels of its k x k HR
  block; the block is valid when at least ``min_valid_fraction`` of its pixels are (default
  0.5, i.e. 2 of 4 at k = 2). Half, not "any": a block with a single return among four is an
  isolated speckle or the fringe of an edge, and averaging it in would teach the network to
  smear lone returns over k x k pixels. LR shape (H/k, W/k).
* ``beams``: keep every k-th row (rows 0, k, 2k, ...), all columns: what a sensor with 1/k of
  the beams sees. Anisotropic: LR shape (H/k, W), scale factors (k, 1).
* ``both``: keep every k-th row and every k-th column (point decimation, no averaging): a
  sensor with 1/k of the beams and 1/k of the columns. LR shape (H/k, W/k).

HR height and width must be multiples of k along the decimated axes (crop first; see
:func:`crop_to_multiple`). Inputs are torch tensors (*, H, W) with any leading batch/channel
dims; masks are bool of the same shape.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from lidarenh.errors import ConfigError

DEGRADATIONS = ("area", "beams", "both")
SCALES = (2, 3, 4)


def scale_factors(degradation: str, scale: int) -> tuple[int, int]:
    """(row factor, column factor) between HR and LR for a degradation."""
    _check(degradation, scale)
    return (scale, 1) if degradation == "beams" else (scale, scale)


def crop_to_multiple(x, factors: tuple[int, int]):
    """Trim (*, H, W) tensor or array to the largest multiple of (row, column) `factors`.

    Keeps the top-left; returns a view.
    """
    fy, fx = factors
    h, w = x.shape[-2] // fy * fy, x.shape[-1] // fx * fx
    return x[..., :h, :w]


def degrade(
    hr: torch.Tensor,
    mask: torch.Tensor,
    scale: int = 2,
    degradation: str = "area",
    min_valid_fraction: float = 0.5,
) -> tuple[torch.Tensor, torch.Tensor]:
    """LR image and LR mask from an HR image and its mask.

    Args:
        hr: (*, H, W) float tensor (any units; normalised or sensor).
        mask: (*, H, W) bool, True = valid pixel.
        scale: 2, 3 or 4.
        degradation: ``"area"``, ``"beams"`` or ``"both"`` (see module docstring).
        min_valid_fraction: ``area`` only: a block is valid when at least this fraction of
            its k*k pixels are valid (at least one pixel in any case).

    Returns:
        lr: (*, H/k, W/k) or, for ``beams``, (*, H/k, W); same dtype as `hr`; 0 where invalid.
        lr_mask: bool, same shape as `lr`.
    """
    _check(degradation, scale)
    if hr.shape != mask.shape:
        raise ValueError(f"image {tuple(hr.shape)} and mask {tuple(mask.shape)} differ in shape")
    if mask.dtype != torch.bool:
        raise ValueError(f"mask must be bool, found {mask.dtype}")
    fy, fx = scale_factors(degradation, scale)
    h, w = hr.shape[-2:]
    if h % fy or w % fx:
        raise ValueError(
            f"{degradation} x{scale} needs H a multiple of {fy} and W of {fx}, found {h} x {w}"
        )
    if degradation == "area":
        return _masked_area(hr, mask, scale, min_valid_fraction)
    lr, lr_mask = hr[..., ::fy, ::fx], mask[..., ::fy, ::fx]
    return lr * lr_mask, lr_mask.clone()


def _masked_area(
    hr: torch.Tensor, mask: torch.Tensor, k: int, min_valid_fraction: float
) -> tuple[torch.Tensor, torch.Tensor]:
    h, w = hr.shape[-2:]
    lead = hr.shape[:-2]
    blocks = (*lead, h // k, k, w // k, k)
    m = mask.to(hr.dtype).reshape(blocks)
    total = (hr.reshape(blocks) * m).sum(dim=(-3, -1))  # (*, H/k, W/k)
    count = m.sum(dim=(-3, -1))
    need = max(1, math.ceil(min_valid_fraction * k * k - 1e-9))
    lr_mask = count >= need
    lr = torch.where(lr_mask, total / count.clamp_min(1), torch.zeros_like(total))
    return lr, lr_mask


def _check(degradation: str, scale: int) -> None:
    if degradation not in DEGRADATIONS:
        raise ConfigError(f"degradation {degradation!r} is not one of {', '.join(DEGRADATIONS)}")
    if scale not in SCALES:
        raise ConfigError(f"scale must be one of {SCALES}, found {scale}")


class Degrade(nn.Module):
    """Module form of :func:`degrade`: ``lr, lr_mask = Degrade(2, "area")(hr, mask)``."""

    def __init__(
        self, scale: int = 2, degradation: str = "area", min_valid_fraction: float = 0.5
    ) -> None:
        super().__init__()
        _check(degradation, scale)
        self.scale = scale
        self.degradation = degradation
        self.min_valid_fraction = min_valid_fraction

    @property
    def factors(self) -> tuple[int, int]:
        """(row, column) factors between HR and LR."""
        return scale_factors(self.degradation, self.scale)

    def forward(
        self, hr: torch.Tensor, mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        return degrade(hr, mask, self.scale, self.degradation, self.min_valid_fraction)

    def extra_repr(self) -> str:
        return f"scale={self.scale}, degradation={self.degradation!r}"
