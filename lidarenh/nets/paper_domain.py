"""CARN that sees lidar images in the paper's 8-bit domain, for training signal SR in it.

The paper's sampler (lidarenh.preprocess.paper) works on 8-bit images: the 99th percentile of
an image's valid pixels becomes 255 (brighter ones clip), then a gamma brightens the dark
texture. :class:`PaperDomainCARN` puts a trainable CARN inside that mapping, exactly as
:class:`lidarenh.nets.carn_div2k.CameraCARNM` does for the camera-pretrained one: sensor units
in, per-image 8-bit domain (as floats in [0, 1]), the CARN, back to sensor units. The loss and
every score stay in lidarenh's units, so a model trained this way and one trained directly in
them (:class:`lidarenh.nets.carn.CARN`) are compared on the same metric.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from lidarenh.nets.carn import CARN
from lidarenh.nets.carn_div2k import robust_peak
from lidarenh.preprocess.normalize import DEFAULT_NORMS, denormalize, normalize
from lidarenh.preprocess.paper import DEFAULT_GAMMA


class PaperDomainCARN(CARN):
    """Single-channel CARN run in the paper's per-image 8-bit domain.

    Args:
        features, scale, groups, skip, column_scale: as :class:`lidarenh.nets.carn.CARN`
            (one channel, no mean shift; `skip` is added in the 8-bit domain).
        transform, norm_scale: the normalisation of input and output (as
            :func:`lidarenh.preprocess.normalize.normalize`; default lidarenh's signal units).
        percentile: the percentile of an image's valid (> 0) pixels that maps to 1 (255 in
            8 bits), as the sampler's ``to_uint8``; the excess of brighter pixels skips the
            network, nearest-upsampled, so nothing bright is lost in sensor units.
        gamma: the paper's gamma, applied before the network and undone after it.

    Input (B, 1, h, w) float32 normalised units, 0 = no return; output (B, 1, h*s, w*s) in the
    same units. The peak is per image (per crop while training).
    """

    def __init__(
        self,
        features: int = 32,
        scale: int = 2,
        groups: int = 1,
        skip: str = "bicubic",
        column_scale: int | None = None,
        transform: str = DEFAULT_NORMS["signal"][0],
        norm_scale: float = DEFAULT_NORMS["signal"][1],
        percentile: float = 99.0,
        gamma: float = DEFAULT_GAMMA,
        in_channels: int = 1,
        mean_shift: list[float] | None = None,
    ):
        if in_channels != 1 or mean_shift is not None:
            raise ValueError("PaperDomainCARN takes one channel and no mean shift")
        if not 0 < percentile <= 100 or not gamma > 0:
            raise ValueError(f"expected 0 < percentile <= 100 and gamma > 0, found "
                             f"{percentile} and {gamma}")
        super().__init__(1, features, scale, groups, None, skip, column_scale)
        self.config.update(transform=transform, norm_scale=float(norm_scale),
                           percentile=float(percentile), gamma=float(gamma))

    def forward(self, x: torch.Tensor, scale: int | None = None) -> torch.Tensor:
        cfg = self.config
        sensor = denormalize(x, cfg["transform"], cfg["norm_scale"]).clamp_min(0)  # (B, 1, h, w)
        peak = robust_peak(sensor, cfg["percentile"])  # (B, 1, 1, 1)
        grey = (sensor / peak).clamp(0, 1) ** (1.0 / cfg["gamma"])  # the paper's 8-bit / 255
        out = super().forward(grey, scale).clamp(0, 1) ** cfg["gamma"] * peak  # (B, 1, sh, sw)
        excess = F.interpolate((sensor - peak).clamp_min(0), size=out.shape[-2:], mode="nearest")
        return normalize(out + excess, cfg["transform"], cfg["norm_scale"])
