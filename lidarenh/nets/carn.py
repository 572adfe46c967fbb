"""CARN and CARN-M: Cascading Residual Networks for fast super-resolution.

After Ahn, Kang and Sohn, "Fast, Accurate, and Lightweight Super-Resolution with Cascading
Residual Network", ECCV 2018, and the authors' reference code (nmhkahn/CARN-pytorch).

Both networks are an entry 3x3 convolution, three cascading blocks tied together by a global
cascade, a pixel-shuffle upsampler and an exit 3x3 convolution:

- a *cascade* runs three units in turn; after each unit the outputs so far (input included) are
  concatenated and fused back to ``features`` channels by a 1x1 convolution + ReLU, which is
  what the next unit reads. The cascading block uses it locally (units = residual units) and the
  network globally (units = cascading blocks).
- CARN's units are plain residual units (3x3, ReLU, 3x3, add, ReLU).
- CARN-M's units are *efficient* residual units (grouped 3x3, ReLU, grouped 3x3, ReLU, 1x1,
  add, ReLU) and the three units of one block share their weights; its upsampler is grouped.

Lidar images have one channel, so ``in_channels=1`` and no mean shift are the defaults. With
``in_channels=3, features=64, scale=0`` (x2/x3/x4 branches) and the reference's frozen RGB mean
shift, CARN has 1,591,939 and CARN-M (``groups=4``) 414,787 trainable parameters, as in the
reference code.

The authors' published CARN-M weights (multi-scale, trained on DIV2K photos) load into
``CARNM(**PUBLISHED_CARNM)`` by renaming their keys (:func:`published_carnm_state`): one
architecture, whatever the file's module layout.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn

# DIV2K RGB mean the reference code subtracts on entry and adds back on exit.
REFERENCE_RGB_MEAN = (0.4488, 0.4371, 0.4040)
MULTI_SCALE = 0  # `scale=0`: one upsampler branch per factor in SCALES, picked at call time
SCALES = (2, 3, 4)
SKIPS = ("none", "nearest", "bilinear", "bicubic")


def conv_relu(in_channels: int, out_channels: int, kernel: int, groups: int = 1) -> nn.Sequential:
    """A same-size convolution followed by ReLU."""
    conv = nn.Conv2d(in_channels, out_channels, kernel, padding=kernel // 2, groups=groups)
    return nn.Sequential(conv, nn.ReLU(inplace=True))


class ResidualUnit(nn.Module):
    """relu(x + conv3(relu(conv3(x)))): CARN's residual unit. (B, C, H, W) -> same."""

    def __init__(self, features: int):
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(features, features, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(features, features, 3, padding=1),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.body(x))


class EfficientResidualUnit(nn.Module):
    """CARN-M's residual-E unit: two grouped 3x3 convolutions, then a 1x1 that mixes groups."""

    def __init__(self, features: int, groups: int):
        super().__init__()
        self.body = nn.Sequential(
            conv_relu(features, features, 3, groups=groups),
            conv_relu(features, features, 3, groups=groups),
            nn.Conv2d(features, features, 1),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.body(x))


class Cascade(nn.Module):
    """Run `depth` units, fusing the concatenation of everything so far after each one.

    Args:
        units: the units to run in order; a single unit is reused `depth` times (weight sharing).
        features: channels of the input and of every unit's output.
        depth: how many units run (and how many 1x1 fusions there are).
    """

    def __init__(self, units: Sequence[nn.Module], features: int, depth: int = 3):
        super().__init__()
        if len(units) not in (1, depth):
            raise ValueError(f"Cascade needs 1 shared unit or {depth} units, got {len(units)}")
        self.units = nn.ModuleList(units)
        # fusion i sees the input plus i + 1 unit outputs
        self.fuse = nn.ModuleList(conv_relu((i + 2) * features, features, 1) for i in range(depth))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        concat, out = x, x
        for i, fuse in enumerate(self.fuse):
            unit = self.units[i % len(self.units)]
            concat = torch.cat([concat, unit(out)], dim=1)  # (B, (i + 2) * C, H, W)
            out = fuse(concat)  # (B, C, H, W)
        return out


class PixelShuffleUpsampler(nn.Module):
    """(B, C, h, w) -> (B, C, h * scale, w * scale) by conv + ReLU + pixel shuffle steps.

    x2 and x4 are one or two x2 steps, x3 is one x3 step, as in the reference code.
    """

    def __init__(self, features: int, scale: int, groups: int = 1):
        super().__init__()
        if scale not in SCALES:
            raise ValueError(f"upsampling factor must be one of {SCALES}, got {scale}")
        steps = [3] if scale == 3 else [2] * (scale // 2)
        layers: list[nn.Module] = []
        for step in steps:
            expand = conv_relu(features, features * step * step, 3, groups)
            layers += [expand, nn.PixelShuffle(step)]  # (B, F*s*s, h, w) -> (B, F, h*s, w*s)
        self.body = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)


class AnisotropicUpsampler(nn.Module):
    """(B, C, h, w) -> (B, C, h * sy, w * sx): one conv + ReLU, then a (sy, sx) pixel shuffle.

    For degradations that drop beams but keep every column (``beams``: factors (k, 1)).
    """

    def __init__(self, features: int, factors: tuple[int, int], groups: int = 1):
        super().__init__()
        self.factors = factors
        self.expand = conv_relu(features, features * factors[0] * factors[1], 3, groups)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        sy, sx = self.factors
        y = self.expand(x)  # (B, F * sy * sx, h, w)
        b, _, h, w = y.shape
        y = y.view(b, -1, sy, sx, h, w).permute(0, 1, 4, 2, 5, 3)  # (B, F, h, sy, w, sx)
        return y.reshape(b, -1, h * sy, w * sx)


class CARN(nn.Module):
    """Cascading Residual Network (Ahn et al. 2018).

    Args:
        in_channels: image channels in and out (1 for a lidar channel, 3 for RGB).
        features: width of every internal layer (64 in the paper).
        scale: upsampling factor 2, 3 or 4, or 0 for one network with x2/x3/x4 branches (the
            factor is then given to `forward`).
        groups: convolution groups of the upsampler (and, for CARN-M, of the residual-E units).
        mean_shift: per-channel mean subtracted on entry and added on exit (frozen, not
            trained), e.g. REFERENCE_RGB_MEAN; None for none.
        skip: "none" (the reference) or an interpolation ("nearest", "bilinear", "bicubic") of
            the input added to the output, so the network learns only the residual detail.
        column_scale: upsampling factor along columns (azimuth) when it differs from `scale`
            (rows), e.g. 1 for the ``beams`` degradation; None = `scale`.

    Input (B, in_channels, h, w) float32; output (B, in_channels, h * s, w * s) (with
    `column_scale`: w * column_scale) in the same units as the input.
    """

    efficient = False  # CARN-M sets True: residual-E units with shared weights

    def __init__(
        self,
        in_channels: int = 1,
        features: int = 64,
        scale: int = 2,
        groups: int = 1,
        mean_shift: Sequence[float] | None = None,
        skip: str = "none",
        column_scale: int | None = None,
    ):
        super().__init__()
        if column_scale is not None and (scale == MULTI_SCALE or not 1 <= column_scale <= 4):
            raise ValueError(f"column_scale must be 1..4 with a single scale, got {column_scale}")
        if scale != MULTI_SCALE and scale not in SCALES:
            raise ValueError(f"scale must be one of {SCALES} or 0 (multi-scale), got {scale}")
        if features % groups:
            raise ValueError(f"features ({features}) must be divisible by groups ({groups})")
        if skip not in SKIPS:
            raise ValueError(f"skip must be one of {SKIPS}, got {skip!r}")
        if mean_shift is not None and len(mean_shift) != in_channels:
            raise ValueError(f"mean_shift needs {in_channels} values, got {len(mean_shift)}")
        # plain values, enough to rebuild the network from a checkpoint
        self.config = dict(
            in_channels=in_channels,
            features=features,
            scale=scale,
            groups=groups,
            mean_shift=None if mean_shift is None else [float(m) for m in mean_shift],
            skip=skip,
            column_scale=column_scale,
        )
        self.scale = scale
        self.scales = SCALES if scale == MULTI_SCALE else (scale,)
        # (row, column) factors of the single-scale network
        self.factors = (scale, scale if column_scale is None else column_scale)
        self.skip = skip
        mean = torch.tensor(mean_shift or [0.0] * in_channels, dtype=torch.float32)
        self.register_buffer("mean", mean.view(1, -1, 1, 1), persistent=False)

        self.entry = nn.Conv2d(in_channels, features, 3, padding=1)
        blocks = [self._block(features, groups) for _ in range(3)]
        self.body = Cascade(blocks, features)
        if self.factors[0] != self.factors[1]:
            self.upsample = nn.ModuleDict(
                {f"x{scale}": AnisotropicUpsampler(features, self.factors, groups)}
            )
        else:
            self.upsample = nn.ModuleDict(
                {f"x{s}": PixelShuffleUpsampler(features, s, groups) for s in self.scales}
            )
        self.exit = nn.Conv2d(features, in_channels, 3, padding=1)

    def _block(self, features: int, groups: int) -> Cascade:
        """One cascading block of three residual units."""
        return Cascade([ResidualUnit(features) for _ in range(3)], features)

    def forward(self, x: torch.Tensor, scale: int | None = None) -> torch.Tensor:
        scale = self._check_scale(scale)
        shifted = x - self.mean
        out = self.body(self.entry(shifted))  # (B, F, h, w)
        out = self.upsample[f"x{scale}"](out)  # (B, F, h * s, w * s)
        out = self.exit(out) + self.mean  # (B, C, h * s, w * s)
        if self.skip != "none":
            factors = self.factors if len(self.scales) == 1 else scale
            out = out + upsample_image(x, factors, self.skip)
        return out

    def _check_scale(self, scale: int | None) -> int:
        if scale is None:
            if len(self.scales) > 1:
                raise ValueError(f"this multi-scale network needs a scale, one of {self.scales}")
            return self.scales[0]
        if scale not in self.scales:
            raise ValueError(f"this network upsamples by {self.scales}, not {scale}")
        return scale


class CARNM(CARN):
    """CARN-M, the mobile CARN: residual-E units, shared within each block, grouped convs.

    Same arguments as CARN; `groups` defaults to 4 as in the paper.
    """

    efficient = True

    def __init__(
        self,
        in_channels: int = 1,
        features: int = 64,
        scale: int = 2,
        groups: int = 4,
        mean_shift: Sequence[float] | None = None,
        skip: str = "none",
        column_scale: int | None = None,
    ):
        super().__init__(in_channels, features, scale, groups, mean_shift, skip, column_scale)

    def _block(self, features: int, groups: int) -> Cascade:
        """One cascading block whose three steps reuse a single residual-E unit."""
        return Cascade([EfficientResidualUnit(features, groups)], features)


def upsample_image(
    x: torch.Tensor, scale: int | tuple[int, int], mode: str = "bicubic"
) -> torch.Tensor:
    """Interpolate (B, C, h, w) to (B, C, h * sy, w * sx) with `mode`; scale = s or (sy, sx).

    The baseline every super-resolution result is compared against (and CARN's optional skip).
    """
    align = False if mode in ("bilinear", "bicubic") else None
    factors = (scale, scale) if isinstance(scale, int) else tuple(scale)
    return F.interpolate(x, scale_factor=factors, mode=mode, align_corners=align)


def count_parameters(net: nn.Module, trainable: bool = True) -> int:
    """Number of (trainable) parameters, each shared tensor counted once."""
    return sum(p.numel() for p in net.parameters() if p.requires_grad or not trainable)


# The published CARN-M (nmhkahn/CARN-pytorch ``carn/model/carn_m.py``, multi-scale, group 4)
# is this CARNM with RGB in and out, x2/x3/x4 branches and the DIV2K mean shift.
PUBLISHED_CARNM = dict(in_channels=3, features=64, scale=MULTI_SCALE, groups=4,
                       mean_shift=REFERENCE_RGB_MEAN)
# published name -> CARNM name, first match wins; groups: block i, fusion j, unit step k
PUBLISHED_NAMES = (
    (r"b(\d)\.b1\.body\.0\.", lambda m: f"body.units.{int(m[1]) - 1}.units.0.body.0.0."),
    (r"b(\d)\.b1\.body\.2\.", lambda m: f"body.units.{int(m[1]) - 1}.units.0.body.1.0."),
    (r"b(\d)\.b1\.body\.4\.", lambda m: f"body.units.{int(m[1]) - 1}.units.0.body.2."),
    (r"b(\d)\.c(\d)\.body\.0\.", lambda m: f"body.units.{int(m[1]) - 1}.fuse.{int(m[2]) - 1}.0."),
    (r"c(\d)\.body\.0\.", lambda m: f"body.fuse.{int(m[1]) - 1}.0."),
    (r"upsample\.up(\d)\.body\.0\.", lambda m: f"upsample.x{m[1]}.body.0.0."),
    (r"upsample\.up(\d)\.body\.3\.", lambda m: f"upsample.x{m[1]}.body.2.0."),
    (r"(entry|exit)\.", lambda m: f"{m[1]}."),
)
# the reference's frozen 1x1 convolutions that CARN's `mean_shift` replaces: (prefix, sign)
PUBLISHED_MEAN_SHIFTS = (("sub_mean.shifter.", -1.0), ("add_mean.shifter.", 1.0))


def published_carnm_state(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The published CARN-M state dict (58 tensors) under the names of
    ``CARNM(**PUBLISHED_CARNM)``: 54 tensors renamed, unchanged; the four mean-shift tensors
    are checked to be the identity plus the DIV2K mean that `mean_shift` applies.

    Raises ValueError naming the first published key no rule consumes, the first network key
    left without a tensor, or a mean shift other than the reference's.
    """
    names = set(CARNM(**PUBLISHED_CARNM).state_dict())
    out: dict[str, torch.Tensor] = {}
    rest = dict(state)
    for prefix, sign in PUBLISHED_MEAN_SHIFTS:
        weight, bias = rest.pop(prefix + "weight", None), rest.pop(prefix + "bias", None)
        mean = sign * torch.tensor(REFERENCE_RGB_MEAN)
        if weight is None or bias is None or weight.shape != (3, 3, 1, 1) or not (
                torch.allclose(weight.view(3, 3), torch.eye(3))
                and torch.allclose(bias, mean, atol=1e-6)):
            raise ValueError(f"expected {prefix}weight/bias = identity and {sign:+.0f} x the "
                             f"DIV2K mean {REFERENCE_RGB_MEAN}")
    for key, value in rest.items():
        for pattern, rename in PUBLISHED_NAMES:
            if (m := re.match(pattern, key)) and (name := rename(m) + key[m.end():]) in names:
                out[name] = value
                break
        else:
            raise ValueError(f"the published key {key!r} has no place in CARNM")
    missing = sorted(names - set(out))
    if missing:
        raise ValueError(f"CARNM's {missing[0]!r} has no published tensor")
    return out


def published_carnm(state: dict[str, torch.Tensor]) -> CARNM:
    """``CARNM(**PUBLISHED_CARNM)`` holding the published weights (strict load, eval mode)."""
    net = CARNM(**PUBLISHED_CARNM)
    net.load_state_dict(published_carnm_state(state), strict=True)
    return net.eval()
