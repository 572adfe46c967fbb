"""ScanNormalized: any SR network made gain-equivariant by dividing each image by its own level.

A signal model trained on Ouster photon counts answers in photon counts, so on a sensor in
other units (KITTI-raw's HDL-64E remission in [0, 1]) it fails by 27 dB
(docs/reports/2026-12-24-signal-units.md). Wrapped in :class:`ScanNormalized`, a network sees
every image at one fixed level, whatever the sensor's units:

1. the input (normalised units) goes back to sensor units (``denormalize``);
2. each image is divided by its own :func:`scan_level` over its valid pixels (x > 0) and
   multiplied by ``reference``, the typical level of the training data, so the inner network
   sees values like those it would see unwrapped;
3. normalised again, the inner network runs, its output goes back to sensor units;
4. it is multiplied by ``level / reference`` and normalised once more.

So ``f(g x) = g f(x)`` in sensor units for any gain ``g`` (to float rounding), and a pixel
without a return (0) stays 0 on the way in and never counts towards the level. The level is
per image: per training crop while training, per full scan (with the tiler's circular margins)
when upsampling; ``lidarenh upsample --tile-columns`` gives each tile its own level.

Input (B, 1, h, w) float32 normalised units (:mod:`lidarenh.preprocess.normalize`), 0 = no
return; output (B, 1, sy*h, sx*w) in the same units. Exports to ONNX: the level is a masked
mean (no sort), the inverse transform is built from exp and log (``exportable=True``).
"""

from __future__ import annotations

import torch
from torch import nn

from lidarenh.nets.spec import net_spec
from lidarenh.preprocess.normalize import DEFAULT_NORMS, denormalize, normalize

LEVELS = ("geometric_mean", "mean")


def scan_level(sensor: torch.Tensor, kind: str = "geometric_mean") -> torch.Tensor:
    """(B, 1, 1, 1) level of each image's valid (> 0) pixels; NaN for an image without any.

    Args:
        sensor: (B, 1, H, W) float, sensor units, >= 0 (0 = no return).
        kind: ``"geometric_mean"`` (``exp(mean log x)``: one bright retro-reflector barely
            moves it) or ``"mean"``. Both scale with the image: level(g x) = g level(x).
    """
    valid = sensor > 0
    count = valid.flatten(1).sum(1).to(sensor.dtype)  # (B,)
    if kind == "geometric_mean":
        logs = torch.where(valid, torch.log(torch.where(valid, sensor, torch.ones_like(sensor))),
                           torch.zeros_like(sensor))
        level = torch.exp(logs.flatten(1).sum(1) / count)  # 0 / 0 = NaN without a return
    else:
        level = (sensor * valid).flatten(1).sum(1) / count
    return level.view(-1, 1, 1, 1)


class ScanNormalized(nn.Module):
    """Runs `net` on each image divided by its own level (see the module docstring).

    Args:
        net: the inner SR network (FastSR, CARN, EdgeSR, ...), (B, 1, h, w) -> (B, 1, sy*h,
            sx*w) in normalised units (a checkpoint's description of it is built first by
            :func:`lidarenh.checkpoint.build_net`).
        transform, norm_scale: the normalisation of input and output, as
            :func:`lidarenh.preprocess.normalize.normalize` (default: lidarenh's signal units).
        reference: the level (sensor units, > 0) every image is brought to before `net`: the
            training data's typical :func:`scan_level`.
        level: how an image's level is measured, one of :data:`LEVELS`.
    """

    # the unit check (lidarenh.sampling.units) never refuses a model that rescales every image
    rescales_each_image = True

    def __init__(self, net: nn.Module, transform: str = DEFAULT_NORMS["signal"][0],
                 norm_scale: float = DEFAULT_NORMS["signal"][1], reference: float = 100.0,
                 level: str = "geometric_mean"):
        super().__init__()
        if not reference > 0:
            raise ValueError(f"reference must be a positive level, found {reference}")
        if level not in LEVELS:
            raise ValueError(f"level must be one of {LEVELS}, got {level!r}")
        normalize(torch.zeros(1), transform, norm_scale)  # checks transform and norm_scale
        self.net = net
        # plain values, enough to rebuild the wrapper and its inner network from a checkpoint
        self.config = dict(net=net_spec(net), transform=transform, norm_scale=float(norm_scale),
                           reference=float(reference), level=level)
        for name in ("scale", "scales", "factors"):  # what SRModule and the exporters read
            if hasattr(net, name):
                setattr(self, name, getattr(net, name))

    def forward(self, x: torch.Tensor, *args) -> torch.Tensor:
        cfg = self.config
        sensor = denormalize(x, cfg["transform"], cfg["norm_scale"], exportable=True)
        sensor = sensor.clamp_min(0)  # (B, 1, h, w)
        level = scan_level(sensor, cfg["level"])  # (B, 1, 1, 1)
        gain = torch.where(torch.isfinite(level) & (level > 0), cfg["reference"] / level,
                           torch.ones_like(level))  # an image without a return: as it is
        inner = normalize(sensor * gain, cfg["transform"], cfg["norm_scale"])
        out = self.net(inner, *args)  # (B, 1, sy*h, sx*w), the inner network's units
        out = denormalize(out, cfg["transform"], cfg["norm_scale"], exportable=True)
        return normalize(out / gain, cfg["transform"], cfg["norm_scale"])
