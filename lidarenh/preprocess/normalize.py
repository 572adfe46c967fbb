"""Per-channel normalisation of lidar images into the units networks train in.

Every channel maps sensor units to roughly [0, 1] by one invertible formula,
``y = f(x) / f(scale)``:

========== ========= ========= ===================================================================
channel    f         scale     why
========== ========= ========= ===================================================================
range      identity  100 m     metres stay metres up to one factor, so range MAE converts back
                               exactly; Ouster OS0/OS1 returns rarely pass 100 m (the city
                               recording's 99.9th percentile is 74 m), farther ones map above 1.
signal     log1p     8192      photon counts are heavy-tailed (median ~60-2000, 99.9th percentile
                               ~5500-6500 on the OS0 recordings): log keeps dark texture apart.
near_ir    log1p     65535     ambient light spans the full 16 bits (2 900 outdoors at night,
                               58 000 under indoor lamps at the 99.9th percentile).
reflectivity log1p   255       calibrated reflectivity is 8-bit (0-100 Lambertian, 101-255
                               retro-reflectors); log stops retro-reflectors from flattening the
                               rest.
========== ========= ========= ===================================================================

The constants are fixed rather than fitted to the training data so that checkpoints trained on
different recordings (or fine-tuned from another sensor) share one unit; they are stored in every
checkpoint through :meth:`ChannelNorm.to_dict`. Nothing is clipped, so the mapping is exactly
invertible. Which pixels are valid is never encoded in the values: masks travel beside the
images, and masked-out pixels are set to 0 here only so outputs are deterministic.
"""

from __future__ import annotations

import torch
from torch import nn

from lidarenh.errors import ConfigError
from lidarenh.preprocess.value_transforms import TRANSFORMS as _TABLE
from lidarenh.preprocess.value_transforms import transform as _transform

# channel -> (transform, scale in sensor units); see the module docstring for the reasons.
DEFAULT_NORMS: dict[str, tuple[str, float]] = {
    "range": ("linear", 100.0),
    "signal": ("log1p", 8192.0),
    "near_ir": ("log1p", 65535.0),
    "reflectivity": ("log1p", 255.0),
}
# the transforms' formulas: lidarenh.preprocess.value_transforms, shared with numpy and numba
TRANSFORMS = tuple(_TABLE)


def normalize(
    image: torch.Tensor,
    transform: str,
    scale: float,
    mask: torch.Tensor | None = None,
) -> torch.Tensor:
    """Sensor units -> normalised units, ``f(x) / f(scale)``.

    Args:
        image: (*, H, W) float tensor in sensor units (metres for range), >= 0.
        transform: a name of :data:`TRANSFORMS`: ``"linear"`` (f = identity) or ``"log1p"``.
        scale: sensor value that maps to 1.
        mask: optional (*, H, W) bool, True = valid; invalid pixels come out as 0.

    Returns:
        Tensor of the same shape and dtype as `image`.
    """
    spec = _transform(transform, scale)
    x = image.clamp_min(0)  # negative sensor values do not exist; log1p needs x > -1
    y = getattr(torch, spec.forward)(x) / spec.unit(float(scale))
    return y if mask is None else y * mask


def denormalize(
    image: torch.Tensor,
    transform: str,
    scale: float,
    mask: torch.Tensor | None = None,
    *,
    exportable: bool = False,
) -> torch.Tensor:
    """Inverse of :func:`normalize`: normalised units -> sensor units (metres for range).

    `exportable`: compute ``f^-1`` from operators ONNX has (:data:`EXPORTABLE_INVERSES`), for a
    network that denormalises inside its exported graph (torch.onnx refuses aten::expm1).
    """
    spec = _transform(transform, scale)
    inverse = EXPORTABLE_INVERSES.get(spec.inverse) if exportable else None
    x = (inverse or getattr(torch, spec.inverse))(image * spec.unit(float(scale)))
    return x if mask is None else x * mask


def expm1_from_exp_log(z: torch.Tensor) -> torch.Tensor:
    """``expm1(z)`` from exp and log only (Kahan's trick: ``(e^z - 1) * z / log(e^z)``), as
    precise as torch.expm1 near 0 (a few 1e-8 relative in float32), unlike ``exp(z) - 1``."""
    u = torch.exp(z)
    d = torch.log(u)
    at_zero = d == 0  # e^z rounded to 1: expm1(z) = z to float precision
    return torch.where(at_zero, z, (u - 1) * (z / torch.where(at_zero, torch.ones_like(d), d)))


# inverse name (lidarenh.preprocess.value_transforms) -> the same function from ONNX operators;
# an inverse not listed here (``positive``) exports as it is
EXPORTABLE_INVERSES = {"expm1": expm1_from_exp_log}


class ChannelNorm(nn.Module):
    """Normalisation of one channel as a module; ``forward`` normalises, ``inverse`` undoes it.

    Holds no trainable state; :meth:`to_dict` / :meth:`from_dict` carry it through checkpoints.

    Example:
        >>> norm = ChannelNorm.for_channel("range")
        >>> norm(torch.tensor([[50.0]]))
        tensor([[0.5000]])
    """

    def __init__(self, channel: str, transform: str, scale: float) -> None:
        super().__init__()
        _transform(transform, scale)
        self.channel = channel
        self.transform = transform
        self.scale = float(scale)

    @classmethod
    def for_channel(cls, channel: str, scale: float | None = None) -> ChannelNorm:
        """The documented default for `channel`, optionally with another `scale`."""
        if channel not in DEFAULT_NORMS:
            raise ConfigError(
                f"unknown channel {channel!r}: expected one of {', '.join(DEFAULT_NORMS)}"
            )
        transform, default_scale = DEFAULT_NORMS[channel]
        return cls(channel, transform, default_scale if scale is None else scale)

    def forward(self, image: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """(*, H, W) sensor units -> normalised units; see :func:`normalize`."""
        return normalize(image, self.transform, self.scale, mask)

    def inverse(self, image: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """(*, H, W) normalised units -> sensor units; see :func:`denormalize`."""
        return denormalize(image, self.transform, self.scale, mask)

    def to_dict(self) -> dict:
        """Plain-JSON form, e.g. ``{"channel": "range", "transform": "linear", "scale": 100.0}``."""
        return {"channel": self.channel, "transform": self.transform, "scale": self.scale}

    @classmethod
    def from_dict(cls, d: dict) -> ChannelNorm:
        """Inverse of :meth:`to_dict`."""
        return cls(d["channel"], d["transform"], float(d["scale"]))

    def extra_repr(self) -> str:
        return f"channel={self.channel!r}, transform={self.transform!r}, scale={self.scale}"
