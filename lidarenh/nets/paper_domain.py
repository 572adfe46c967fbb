"""CARN that sees lidar images in the paper's 8-bit domain: trained there, or camera-pretrained.

The paper's sampler (lidarenh.preprocess.paper) works on 8-bit images: the 99th percentile of
an image's valid pixels becomes 255 (brighter ones clip), then a gamma brightens the dark
texture. Both networks here put a CARN inside that mapping: sensor units in, per-image 8-bit
domain (as floats in [0, 1]), the CARN, back to sensor units. The loss and every score stay in
lidarenh's units, so they and a model trained directly in them
(:class:`lidarenh.nets.carn.CARN`) are compared on the same metric.

- :class:`PaperDomainCARN`: a trainable single-channel CARN in that domain.
- :class:`CameraCARNM`: the CARN authors' published CARN-M, trained on DIV2K camera photos
  (``../shared/weights/carn_m-div2k.pth``, MIT; Ahn, Kang and Sohn, ECCV 2018,
  nmhkahn/CARN-pytorch), run as the paper ran its camera model on lidar images: the 8-bit
  image as grey RGB, x2, back to grey (BT.601 luma). Its weights are the published state dict
  renamed into :class:`lidarenh.nets.carn.CARNM` (:func:`lidarenh.nets.carn.
  published_carnm_state`); :func:`camera_checkpoint` wraps the bare ``.pth`` as a lidarenh SR
  checkpoint so :func:`lidarenh.checkpoint.load_checkpoint` and every consumer of SR
  checkpoints accept it.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from lidarenh.data.value_stats import value_statistics
from lidarenh.nets.carn import CARN, CARNM, PUBLISHED_CARNM, published_carnm_state
from lidarenh.preprocess.normalize import DEFAULT_NORMS, denormalize, normalize
from lidarenh.preprocess.paper import DEFAULT_GAMMA

BT601_LUMA = (0.299, 0.587, 0.114)  # RGB -> grey, as OpenCV's RGB2GRAY
CAMERA_SOURCE = "CARN-M of nmhkahn/CARN-pytorch, pretrained on DIV2K camera photos (x2/x3/x4)"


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
    near-IR) gets the same treatment. ``carn`` is ``CARNM(**PUBLISHED_CARNM)``.
    """

    def __init__(self, transform: str = "log1p", scale: float = DEFAULT_NORMS["signal"][1],
                 percentile: float = 99.0, gamma: float = DEFAULT_GAMMA):
        super().__init__()
        self.config = dict(transform=transform, scale=float(scale),
                           percentile=float(percentile), gamma=float(gamma))
        self.carn = CARNM(**PUBLISHED_CARNM)
        self.register_buffer("luma", torch.tensor(BT601_LUMA).view(1, 3, 1, 1), persistent=False)

    # The normalisation's formulas (lidarenh.preprocess.value_transforms) inside the exported
    # graph, written as exp(.) - 1 and log(. + 1): ONNX has no expm1 (torch.onnx refuses
    # aten::expm1 at opset 17), so this graph cannot call preprocess.normalize.denormalize.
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


def is_published_carnm(state: dict) -> bool:
    """True when `state` is the published CARN-M state dict (every tensor has its place in
    CARNM and none is missing, :func:`lidarenh.nets.carn.published_carnm_state`)."""
    if not state or not all(isinstance(v, torch.Tensor) for v in state.values()):
        return False
    try:
        published_carnm_state(state)
    except ValueError:
        return False
    return True


def camera_checkpoint(state: dict) -> dict:
    """The bare published state dict as a lidarenh SR checkpoint for signal x2.

    The ``"lidarenh"`` entry is what a trained SR checkpoint carries (see
    :mod:`lidarenh.checkpoint`); weights sit under ``carn.`` of :class:`CameraCARNM`, renamed
    into CARNM's names.
    """
    transform, scale = DEFAULT_NORMS["signal"]
    net = CameraCARNM(transform, scale)
    cls = type(net)
    info = {
        "kind": "sr", "format": 1, "state_prefix": "",
        "net": {"class_path": f"{cls.__module__}.{cls.__qualname__}",
                "init_args": dict(net.config)},
        "channel": "signal", "scale": 2, "scales": [2], "factors": [2, 2],
        "normalization": {"channel": "signal", "transform": transform, "scale": float(scale)},
        "degradation": "area",  # how sr_quality makes LR lidar scans, as for lidar-trained SR
        "domain": "paper 8-bit: 99th percentile = 255, gamma, grey RGB",
        "data": {"source": CAMERA_SOURCE, "photos": "DIV2K"},
        "value_statistics": camera_statistics(),
    }
    renamed = published_carnm_state(state)
    return {"lidarenh": info, "state_dict": {f"carn.{k}": v for k, v in renamed.items()}}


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
