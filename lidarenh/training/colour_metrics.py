"""Colorization metrics over valid pixels: chroma error, colourfulness, spatial coherence;
and :func:`colour_panel`, the input | prediction | target image of a batch.

Chroma tensors are (B, 2, H, W) Lab (a, b) / 128 (lidarenh.preprocess.colour); the metrics
report Lab units (x 128) so numbers read like colour science ones. Masks are (B, 1, H, W)
bool, True where the scan has a return.

Spatial coherence ("colour is not noise"): the *chroma roughness* is the mean absolute Lab
(a, b) difference between 4-neighbours that are both valid. A prediction whose roughness is
close to the target's (ratio ~1) paints regions; per-pixel noise of the same strength as the
prediction's own spread gives a ratio far above 1 (see :func:`noise_roughness`).
"""

from __future__ import annotations

import torch

from lidarenh.preprocess.colour import AB_UNIT, compose_rgb


def chroma_l1(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """(B,) mean |a - a*| + |b - b*| / 2 over each image's valid pixels, Lab units (NaN if none)."""
    m = mask.expand_as(pred).to(pred.dtype)
    count = m.flatten(1).sum(1)
    err = ((pred - target).abs() * m).flatten(1).sum(1) * AB_UNIT
    return torch.where(count > 0, err / count.clamp_min(1), torch.full_like(err, torch.nan))


def chroma_roughness(chroma: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """(B,) mean |chroma difference| between valid 4-neighbours, Lab units (NaN if none).

    Columns wrap around (a scan is 360 degrees); rows do not.
    """
    m = mask.to(chroma.dtype)  # (B, 1, H, W)
    diffs, pairs = [], []
    right = torch.roll(chroma, -1, dims=-1)
    m_right = m * torch.roll(m, -1, dims=-1)
    diffs.append(((chroma - right).abs() * m_right).flatten(1).sum(1))
    pairs.append(m_right.flatten(1).sum(1) * chroma.shape[1])
    m_down = m[..., :-1, :] * m[..., 1:, :]
    down = (chroma[..., :-1, :] - chroma[..., 1:, :]).abs() * m_down
    diffs.append(down.flatten(1).sum(1))
    pairs.append(m_down.flatten(1).sum(1) * chroma.shape[1])
    total, count = sum(diffs), sum(pairs)
    out = total / count.clamp_min(1) * AB_UNIT
    return torch.where(count > 0, out, torch.full_like(out, torch.nan))


def noise_roughness(chroma: torch.Tensor, mask: torch.Tensor, seed: int = 0) -> torch.Tensor:
    """(B,) roughness of the same valid chroma values shuffled over the valid pixels.

    The reference for "noise": identical colour histogram, no spatial structure.
    """
    g = torch.Generator(device="cpu").manual_seed(seed)
    shuffled = chroma.clone()
    for i in range(chroma.shape[0]):
        idx = mask[i, 0].nonzero(as_tuple=True)
        perm = torch.randperm(idx[0].numel(), generator=g).to(chroma.device)
        values = chroma[i][:, idx[0], idx[1]]  # (2, N)
        shuffled[i][:, idx[0], idx[1]] = values[:, perm]
    return chroma_roughness(shuffled, mask)


def colour_panel(lum, pred, target, mask) -> torch.Tensor:
    """(3, n*H, 3*W) float image: rows of input (grey) | prediction | target, black holes."""
    rows = []
    for i in range(lum.shape[0]):
        m = mask[i].to(lum.dtype)
        grey = lum[i].expand(3, -1, -1) * m
        rows.append(torch.cat([grey, compose_rgb(lum[i], pred[i]) * m,
                               compose_rgb(lum[i], target[i]) * m], dim=-1))
    return torch.cat(rows, dim=-2).detach().float().cpu().clamp(0, 1)
