"""FastSR: a sensor-rate x2 super-resolution network for one CPU core.

After the low-resolution-space designs of ESPCN (Shi et al., "Real-Time Single Image and Video
Super-Resolution Using an Efficient Sub-Pixel Convolutional Neural Network", CVPR 2016) and the
efficient residual units of CARN-M (Ahn et al., ECCV 2018; lidarenh.nets.carn): every layer
runs at the input resolution, the x2 output comes from one sub-pixel (pixel-shuffle)
convolution, and the network only adds residual detail to an interpolation of its input.

Layout: entry 3x3 conv (1 -> F) + ReLU; `blocks` efficient residual units (grouped 3x3, ReLU,
1x1, add, ReLU); a 3x3 conv F -> s^2 rearranged by pixel shuffle to (1, s*h, s*w); plus the
`skip` interpolation of the input. With F = 8, 2 blocks and groups 2 ("nano") it has 1,108
parameters and ~1.1 k multiply-adds per input pixel (0.14 G per 128 x 1024 frame); CARN with 32
features (the reference signal model) has 241 k parameters and ~200x the compute.

With ``combine="gate"`` (for range) the output is instead a convex choice, per output pixel,
between two interpolations of the input: ``g * nearest + (1 - g) * bilinear``, the bilinear one
skipping holes (a weighted mean of the valid low-resolution depths under its footprint, 0 where
none is), ``g`` a sigmoid of the sub-pixel convolution. On one surface the blend follows it; at a
depth edge the gate keeps the pixel's own depth instead of a value between the two surfaces (a
flying point), as :class:`lidarenh.nets.edge_sr.EdgeSR` does with a softmax over nine candidates,
but at the cost of one sigmoid per output pixel instead of nine exponentials, so it runs at
sensor rate on one core. The output never leaves the range of the depths it interpolates.

Input (B, 1, h, w) float32 normalised units; output (B, 1, 2h, 2w) in the same units.
"""

from __future__ import annotations

import torch
from torch import nn

from lidarenh.nets.carn import SKIPS, upsample_image

PRESETS = {  # name -> (features, blocks, groups)
    "nano": (8, 2, 2),  # sensor rate on one core at 128 x 1024 (the realtime bench's model)
    "small": (16, 3, 4),
}
COMBINES = ("residual", "gate")


class FastResidualUnit(nn.Module):
    """Grouped 3x3 -> ReLU -> 1x1 (mixes the groups) -> + input -> ReLU; (B, F, h, w) kept."""

    def __init__(self, features: int, groups: int):
        super().__init__()
        self.spatial = nn.Conv2d(features, features, 3, padding=1, groups=groups)
        self.mix = nn.Conv2d(features, features, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(x + self.mix(torch.relu(self.spatial(x))))


class FastSR(nn.Module):
    """Low-resolution-space residual SR with a sub-pixel output (see the module docstring).

    Args:
        features: width F of the internal layers.
        blocks: number of efficient residual units.
        groups: groups of their 3x3 convolutions (F must be divisible by it).
        scale: upsampling factor (rows and columns).
        skip: interpolation of the input added to the output ("nearest", "bilinear",
            "bicubic"; "none" for a plain network); residual combine only.
        combine: "residual" (the network's detail added to the skip) or "gate" (a gated
            choice between nearest and hole-skipping bilinear depths; module docstring).
        depth_floor: with the gate, the smallest input value that is a return (normalised
            units); below it a pixel is a hole.
    """

    def __init__(self, features: int = 8, blocks: int = 2, groups: int = 2, scale: int = 2,
                 skip: str = "bilinear", combine: str = "residual", depth_floor: float = 1e-4):
        super().__init__()
        if features % groups:
            raise ValueError(f"features ({features}) must be divisible by groups ({groups})")
        if skip not in SKIPS:
            raise ValueError(f"skip must be one of {SKIPS}, got {skip!r}")
        if not 2 <= scale <= 4:
            raise ValueError(f"scale must be 2, 3 or 4, got {scale}")
        if combine not in COMBINES:
            raise ValueError(f"combine must be one of {COMBINES}, got {combine!r}")
        # plain values, enough to rebuild the network from a checkpoint
        self.config = dict(features=features, blocks=blocks, groups=groups, scale=scale,
                           skip=skip)
        if combine == "gate":  # only then: a residual model's config stays what older code reads
            self.config.update(combine=combine, depth_floor=float(depth_floor))
        self.combine, self.depth_floor = combine, float(depth_floor)
        self.scale, self.scales, self.factors, self.skip = scale, (scale,), (scale, scale), skip
        self.entry = nn.Conv2d(1, features, 3, padding=1)
        self.body = nn.Sequential(*[FastResidualUnit(features, groups) for _ in range(blocks)])
        self.to_subpixels = nn.Conv2d(features, scale * scale, 3, padding=1)
        self.shuffle = nn.PixelShuffle(scale)

    @classmethod
    def from_preset(cls, name: str, **overrides) -> FastSR:
        """A preset of :data:`PRESETS` ("nano", "small"), keyword arguments on top."""
        if name not in PRESETS:
            raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
        features, blocks, groups = PRESETS[name]
        return cls(**{"features": features, "blocks": blocks, "groups": groups, **overrides})

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.body(torch.relu(self.entry(x)))  # (B, F, h, w)
        out = self.shuffle(self.to_subpixels(out))  # (B, 1, s*h, s*w)
        if self.combine == "gate":
            gate = torch.sigmoid(out)
            return gate * upsample_image(x, self.factors, "nearest") \
                + (1 - gate) * hole_skipping_bilinear(x, self.factors, self.depth_floor)
        if self.skip != "none":
            out = out + upsample_image(x, self.factors, self.skip)
        return out


def hole_skipping_bilinear(x: torch.Tensor, factors: tuple[int, int],
                           depth_floor: float) -> torch.Tensor:
    """Bilinear upsampling of (B, 1, h, w) depths that skips holes (values <= `depth_floor`):
    each output is the bilinear-weighted mean of the valid inputs under its footprint, 0 where
    there is none. (B, 1, h * sy, w * sx)."""
    valid = (x > depth_floor).to(x.dtype)
    total = upsample_image(x * valid, factors, "bilinear")
    weight = upsample_image(valid, factors, "bilinear")
    have = weight > 1e-6
    return torch.where(have, total / torch.where(have, weight, torch.ones_like(weight)),
                       torch.zeros_like(total))
