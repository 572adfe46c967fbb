"""Spectral-norm patch critic for colorization GAN training (after DeOldify's `gan_critic`).

A stack of spectral-normalised stride-2 convolutions with LeakyReLU and dropout, ending in a
1-channel map: each output pixel scores one receptive-field patch of the (L, a, b) input as
"target-like" (high) or "generated" (low). Being fully convolutional it takes 128 x 1024 and
256 x 2048 images (and crops) alike. Spectral norm on every layer keeps the critic
1-Lipschitz-ish, which DeOldify relies on instead of a gradient penalty.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn.utils.parametrizations import spectral_norm


def _sn_conv(cin: int, cout: int, k: int, stride: int) -> nn.Module:
    return spectral_norm(nn.Conv2d(cin, cout, k, stride=stride, padding=(k - 1) // 2))


class PatchCritic(nn.Module):
    """Patch critic: (B, in_channels, H, W) -> (B, 1, H / 2**n_down, W / 2**n_down) logits.

    Args:
        in_channels: 3 for (L, a, b) with L in [0, 1] and a, b in [-1, 1].
        width: channels after the first layer; doubled at each downsampling.
        n_down: stride-2 layers (patch size grows as 2**n_down).
        dropout: dropout after each downsampling (DeOldify uses 0.15-0.5 to slow the critic).
    """

    def __init__(
        self, in_channels: int = 3, width: int = 32, n_down: int = 3, dropout: float = 0.15
    ):
        super().__init__()
        layers: list[nn.Module] = [_sn_conv(in_channels, width, 3, 1), nn.LeakyReLU(0.2)]
        ch = width
        for _ in range(n_down):
            layers += [
                nn.Dropout2d(dropout),
                _sn_conv(ch, ch * 2, 4, 2), nn.LeakyReLU(0.2),
                _sn_conv(ch * 2, ch * 2, 3, 1), nn.LeakyReLU(0.2),
            ]
            ch *= 2
        layers.append(_sn_conv(ch, 1, 3, 1))
        self.net = nn.Sequential(*layers)

    def forward(self, lab: torch.Tensor) -> torch.Tensor:
        """(B, C, H, W) -> (B, 1, h, w) patch logits (unbounded; for BCE-with-logits)."""
        return self.net(lab)
