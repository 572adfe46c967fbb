"""The camera-pretrained CARN-M of the CARN authors, loaded exactly, and run on lidar images.

After Ahn, Kang and Sohn, "Fast, Accurate, and Lightweight Super-Resolution with Cascading
Residual Network", ECCV 2018, and the architecture of their reference code
(nmhkahn/CARN-pytorch, ``carn/model/carn_m.py`` and ``ops.py``), whose published multi-scale
CARN-M weights were trained on DIV2K photos (``../shared/weights/carn_m-div2k.pth``, MIT).

:class:`ReferenceCARNM` has exactly the reference's module tree, so the published state dict
(58 tensors, 414,811 numbers) loads with ``strict=True`` and every tensor is used:

- ``sub_mean`` / ``add_mean``: frozen 1x1 convolutions that subtract / add the DIV2K RGB mean;
- ``entry`` 3x3 conv, three cascading blocks ``b1..b3`` tied by the global 1x1 fusions
  ``c1..c3``; inside a block ONE residual-E unit ``b1`` (grouped 3x3, ReLU, grouped 3x3, ReLU,
  1x1, add, ReLU) runs three times, each output fused by the block's own ``c1..c3``;
- ``upsample.up2/up3/up4``: grouped 3x3 conv to 4 (9) times the features, ReLU, pixel shuffle
  (x4 is two x2 steps); ``exit`` 3x3 conv back to RGB.

The existing :class:`lidarenh.nets.carn.CARNM` is the same network with another module layout
(the one lidarenh trains); this file exists so the published tensors load by name, unchanged.

:class:`CameraCARNM` runs it as the paper ran its camera model on lidar images: the image is
mapped to the paper's 8-bit domain (the sampler's ``to_uint8`` scale: the 99th percentile of
the valid pixels is 1, brighter pixels clip; then the paper's gamma), given to the network as
grey RGB, upsampled x2, turned back to grey (BT.601 luma) and mapped back to the units it came
in. :func:`reference_checkpoint` wraps the bare ``.pth`` state dict as a lidarenh SR checkpoint
so :func:`lidarenh.checkpoint.load_checkpoint` and every consumer of SR checkpoints accept it.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from lidarenh.data.value_stats import value_statistics
from lidarenh.preprocess.normalize import DEFAULT_NORMS
from lidarenh.preprocess.paper import DEFAULT_GAMMA

DIV2K_RGB_MEAN = (0.4488, 0.4371, 0.4040)  # what the reference subtracts on entry
FEATURES, GROUPS, SCALES = 64, 4, (2, 3, 4)
BT601_LUMA = (0.299, 0.587, 0.114)  # RGB -> grey, as OpenCV's RGB2GRAY
CLASS_PATH = "lidarenh.nets.carn_div2k.CameraCARNM"
SOURCE = "CARN-M of nmhkahn/CARN-pytorch, pretrained on DIV2K camera photos (x2/x3/x4)"


class MeanShift(nn.Module):
    """Frozen 1x1 conv adding ``sign * DIV2K_RGB_MEAN`` to (B, 3, H, W) RGB in [0, 1]."""

    def __init__(self, sign: float):
        super().__init__()
        self.shifter = nn.Conv2d(3, 3, 1)
        with torch.no_grad():  # the file holds the same identity and mean; set for clarity
            self.shifter.weight.copy_(torch.eye(3).view(3, 3, 1, 1))
            self.shifter.bias.copy_(sign * torch.tensor(DIV2K_RGB_MEAN))
        self.shifter.requires_grad_(False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.shifter(x)


class ConvReLU(nn.Module):
    """``body = [conv, ReLU]`` (the reference's BasicBlock): same-size conv then ReLU."""

    def __init__(self, in_channels: int, out_channels: int, kernel: int, groups: int = 1):
        super().__init__()
        conv = nn.Conv2d(in_channels, out_channels, kernel, padding=kernel // 2, groups=groups)
        self.body = nn.Sequential(conv, nn.ReLU())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)


class ResidualE(nn.Module):
    """Residual-E unit: relu(x + 1x1(relu(g3x3(relu(g3x3(x)))))). (B, 64, H, W) -> same."""

    def __init__(self, features: int = FEATURES, groups: int = GROUPS):
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(features, features, 3, padding=1, groups=groups),
            nn.ReLU(),
            nn.Conv2d(features, features, 3, padding=1, groups=groups),
            nn.ReLU(),
            nn.Conv2d(features, features, 1),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.body(x))


def cascade(x: torch.Tensor, units: list[nn.Module], fusions: list[nn.Module]) -> torch.Tensor:
    """Run each unit on the last fused output; fuse the concatenation of all outputs so far."""
    concat = out = x
    for unit, fuse in zip(units, fusions, strict=True):
        concat = torch.cat([concat, unit(out)], dim=1)  # (B, (i + 2) * 64, H, W)
        out = fuse(concat)  # (B, 64, H, W)
    return out


class CascadingBlockM(nn.Module):
    """CARN-M's cascading block: one shared residual-E unit ``b1`` run three times."""

    def __init__(self, features: int = FEATURES, groups: int = GROUPS):
        super().__init__()
        self.b1 = ResidualE(features, groups)
        self.c1 = ConvReLU(2 * features, features, 1)
        self.c2 = ConvReLU(3 * features, features, 1)
        self.c3 = ConvReLU(4 * features, features, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return cascade(x, [self.b1] * 3, [self.c1, self.c2, self.c3])


class UpsampleBranch(nn.Module):
    """(B, 64, h, w) -> (B, 64, h*s, w*s): [grouped conv to 64*k*k, ReLU, shuffle k] steps."""

    def __init__(self, scale: int, features: int = FEATURES, groups: int = GROUPS):
        super().__init__()
        steps = [3] if scale == 3 else [2] * int(math.log2(scale))
        layers: list[nn.Module] = []
        for k in steps:  # keys body.0 (and body.3 for x4), as in the reference
            layers += [nn.Conv2d(features, features * k * k, 3, padding=1, groups=groups),
                       nn.ReLU(), nn.PixelShuffle(k)]
        self.body = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)


class MultiScaleUpsampler(nn.Module):
    """The reference's multi-scale upsampler: one branch ``up2/up3/up4`` per factor."""

    def __init__(self, features: int = FEATURES, groups: int = GROUPS):
        super().__init__()
        self.up2 = UpsampleBranch(2, features, groups)
        self.up3 = UpsampleBranch(3, features, groups)
        self.up4 = UpsampleBranch(4, features, groups)

    def forward(self, x: torch.Tensor, scale: int) -> torch.Tensor:
        return {2: self.up2, 3: self.up3, 4: self.up4}[scale](x)


class ReferenceCARNM(nn.Module):
    """The reference multi-scale CARN-M (group 4). RGB (B, 3, h, w) in [0, 1] ->
    (B, 3, h*s, w*s), roughly [0, 1] (not clamped), for s in 2, 3, 4."""

    def __init__(self):
        super().__init__()
        self.sub_mean, self.add_mean = MeanShift(-1.0), MeanShift(1.0)
        self.entry = nn.Conv2d(3, FEATURES, 3, padding=1)
        self.b1, self.b2, self.b3 = CascadingBlockM(), CascadingBlockM(), CascadingBlockM()
        self.c1 = ConvReLU(2 * FEATURES, FEATURES, 1)
        self.c2 = ConvReLU(3 * FEATURES, FEATURES, 1)
        self.c3 = ConvReLU(4 * FEATURES, FEATURES, 1)
        self.upsample = MultiScaleUpsampler()
        self.exit = nn.Conv2d(FEATURES, 3, 3, padding=1)

    def forward(self, rgb: torch.Tensor, scale: int = 2) -> torch.Tensor:
        if scale not in SCALES:
            raise ValueError(f"CARN-M upsamples by {SCALES}, not {scale}")
        x = self.entry(self.sub_mean(rgb))  # (B, 64, h, w)
        x = cascade(x, [self.b1, self.b2, self.b3], [self.c1, self.c2, self.c3])
        return self.add_mean(self.exit(self.upsample(x, scale)))  # (B, 3, h*s, w*s)


def reference_keys() -> set[str]:
    """The tensor names of the published state dict."""
    return set(ReferenceCARNM().state_dict())


def robust_peak(x: torch.Tensor, percentile: float) -> torch.Tensor:
    """(B, 1, 1, 1) `percentile` of each image's positive pixels (numpy's linear rule), 1 where
    an image has none. x: (B, 1, H, W) >= 0. Sort-based, so it exports to ONNX."""
    flat = x.flatten(1)  # (B, N)
    values, _ = torch.sort(flat, dim=1)  # zeros (no return) first
    count = (flat > 0).sum(1, keepdim=True)  # (B, 1)
    first = flat.shape[1] - count  # index of the smallest positive value
    pos = (count - 1).clamp_min(0).to(x.dtype) * (percentile / 100.0)
    lo = torch.floor(pos)
    hi = torch.minimum(lo + 1, (count - 1).clamp_min(0).to(x.dtype))
    v_lo = values.gather(1, (first + lo.long()).clamp_max(flat.shape[1] - 1))
    v_hi = values.gather(1, (first + hi.long()).clamp_max(flat.shape[1] - 1))
    peak = v_lo + (pos - lo) * (v_hi - v_lo)  # (B, 1)
    peak = torch.where(peak > 0, peak, torch.ones_like(peak))
    return peak.view(-1, 1, 1, 1)


class CameraCARNM(nn.Module):
    """The DIV2K CARN-M on one lidar channel, in the paper's 8-bit domain, x2.

    Args:
        transform, scale: the normalisation of the input and output (as
            :func:`lidarenh.preprocess.normalize.normalize`; default: lidarenh's signal units),
            undone on entry and redone on exit so the network sees sensor units.
        percentile: the percentile of the valid pixels that becomes 1 (255 in 8 bits), as the
            sampler's ``to_uint8``; brighter pixels are clipped for the network and their
            excess is added back nearest-upsampled, so nothing bright is lost in sensor units.
        gamma: the paper's gamma brightening applied before the network and undone after.

    Input (B, 1, h, w) float32 normalised units, 0 = no return; output (B, 1, 2h, 2w) in the
    same units. The 8-bit mapping is per image, so any intensity channel (signal, reflectivity,
    near-IR) gets the same treatment.
    """

    def __init__(self, transform: str = "log1p", scale: float = DEFAULT_NORMS["signal"][1],
                 percentile: float = 99.0, gamma: float = DEFAULT_GAMMA):
        super().__init__()
        self.config = dict(transform=transform, scale=float(scale),
                           percentile=float(percentile), gamma=float(gamma))
        self.carn = ReferenceCARNM()
        self.register_buffer("luma", torch.tensor(BT601_LUMA).view(1, 3, 1, 1), persistent=False)

    def _to_sensor(self, y: torch.Tensor) -> torch.Tensor:
        if self.config["transform"] == "log1p":
            return torch.exp(y.clamp_min(0) * math.log1p(self.config["scale"])) - 1.0
        return y.clamp_min(0) * self.config["scale"]

    def _from_sensor(self, x: torch.Tensor) -> torch.Tensor:
        if self.config["transform"] == "log1p":
            return torch.log(x + 1.0) / math.log1p(self.config["scale"])
        return x / self.config["scale"]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        sensor = self._to_sensor(x)  # (B, 1, h, w)
        peak = robust_peak(sensor, self.config["percentile"])  # (B, 1, 1, 1)
        grey = (sensor / peak).clamp(0, 1) ** (1.0 / self.config["gamma"])  # paper's 8-bit / 255
        rgb = self.carn(grey.expand(-1, 3, -1, -1), 2).clamp(0, 1)  # (B, 3, 2h, 2w)
        out = (rgb * self.luma).sum(1, keepdim=True) ** self.config["gamma"] * peak
        excess = F.interpolate((sensor - peak).clamp_min(0), scale_factor=2, mode="nearest")
        return self._from_sensor(out + excess)  # (B, 1, 2h, 2w)


def is_reference_state(state: dict) -> bool:
    """True when `state` is the published CARN-M state dict (exactly its 58 tensor names)."""
    return set(state) == reference_keys() and all(isinstance(v, torch.Tensor)
                                                  for v in state.values())


def reference_checkpoint(state: dict) -> dict:
    """The bare published state dict as a lidarenh SR checkpoint for signal x2.

    The ``"lidarenh"`` entry is what a trained SR checkpoint carries (see
    :mod:`lidarenh.checkpoint`); weights sit under ``carn.`` of :class:`CameraCARNM`.
    """
    transform, scale = DEFAULT_NORMS["signal"]
    net = CameraCARNM(transform, scale)
    info = {
        "kind": "sr", "format": 1, "state_prefix": "",
        "net": {"class_path": CLASS_PATH, "init_args": dict(net.config)},
        "channel": "signal", "scale": 2, "scales": [2], "factors": [2, 2],
        "normalization": {"channel": "signal", "transform": transform, "scale": float(scale)},
        "degradation": "area",  # how sr_quality makes LR lidar scans, as for lidar-trained SR
        "domain": "paper 8-bit: 99th percentile = 255, gamma, grey RGB",
        "data": {"source": SOURCE, "photos": "DIV2K"},
        "value_statistics": camera_statistics(),
    }
    return {"lidarenh": info, "state_dict": {f"carn.{k}": v for k, v in state.items()}}


def camera_statistics() -> dict:
    """The ``value_statistics`` (lidarenh.data.value_stats) of the DIV2K model: 8-bit photos,
    reached from any sensor unit by the per-scan mapping of :class:`CameraCARNM`."""
    transform, scale = DEFAULT_NORMS["signal"]
    channel = {"units": "8-bit grey (DIV2K camera photos as grey RGB, 0-255)", "range": [0, 255],
               "pooled": None, "sources": {}}
    of = ("not measured here (DIV2K is not available); every scan is mapped to 8 bits by its "
          "own 99th percentile of valid pixels before the network, so any sensor unit reaches "
          "it in its training range")
    return value_statistics({"signal": channel},
                            {"channel": "signal", "transform": transform, "scale": float(scale)},
                            scale_invariant=True, of=of)
