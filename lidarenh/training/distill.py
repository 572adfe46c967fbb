"""Distillation for SR training: a frozen teacher SR model whose outputs the network also learns.

A sensor-rate network (FastSR) is far smaller than the reference model, and what the sampler
needs from it is the reference model's image, not only the ground truth's: keypoints are found
on the textures the SR model draws. With ``SRModule(teacher=CKPT, teacher_weight=w)`` the
pixel loss is ``(1 - w) * loss(sr, hr) + w * loss(sr, teacher(lr))`` over the valid pixels.
The teacher must enhance the same channel at the same scale with the same normalisation; it
stays outside the student's weights (nothing of it is saved in the student's checkpoint).
"""

from __future__ import annotations

import torch
from torch import nn

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import ConfigError, fail


class Teacher:
    """A frozen SR network in eval mode, called on normalised LR batches."""

    def __init__(self, path: str, channel: str, scale: int, normalization: dict, weight: float):
        if not 0.0 < weight <= 1.0:
            raise ConfigError(f"teacher_weight must lie in (0, 1], not {weight!r}")
        net, info, _ = load_checkpoint(path, expected_kind="sr", scale=scale)
        for key, want in (("channel", channel), ("normalization", normalization)):
            if info.get(key) != want:
                raise fail(path, f"a teacher SR model with {key} {want!r}",
                           f"one with {info.get(key)!r}")
        for p in net.parameters():
            p.requires_grad_(False)
        self.net: nn.Module = net.eval()
        self.scale, self.weight, self.path = scale, weight, path
        self.multi_scale = len(info.get("scales") or [scale]) > 1

    @torch.no_grad()
    def __call__(self, lr: torch.Tensor) -> torch.Tensor:
        """(B, 1, h, w) -> the teacher's (B, 1, h*s, w*s), on `lr`'s device."""
        self.net.to(lr.device)
        return self.net(lr, self.scale) if self.multi_scale else self.net(lr)
