"""The downstream-aware objective: keypoints that repeat across consecutive frames.

The sampler keeps the points under keypoints that are found again, and matched, in the next
frame (the paper's Algorithm 1), and the judge scores keypoint repeatability by reprojection
(lidarenh.odometry.repeatability). This objective rewards exactly that on the enhanced images of
two consecutive scans t and t + 1 whose pixel correspondences are known from range, sensor
geometry and relative pose (lidarenh.data.frame_pairs):

* **repeatability**: a differentiable corner response (kornia's Harris response) of each
  enhanced image, on the image as the detector sees it (each image scaled by its 99th
  percentile and gamma-brightened, as lidarenh.preprocess.paper does before detection),
  compressed to ``log(1 + relu(R) / mean relu(R))`` (a mean over both images, so one global
  contrast change cannot lower the term); over the corresponding pixels, a corner of t with no
  corner within the judge's radius of its match in t + 1 costs (t + 1's map sampled bilinearly
  at the match), and so does one that appears only in t + 1 (:func:`repeatability_term`);
* **descriptor**: an InfoNCE (contrastive) loss over `samples` corresponding pixels per image
  pair, drawn with probability growing with t's response (keypoints matter more than flat
  wall): each pixel's descriptor is its `patch` x `patch` neighbourhood of the detector's image,
  mean-free and L2-normalised (what a patch descriptor such as ORB's compares); the descriptor
  at t must be nearest to its own correspondence at t + 1 among all sampled ones.

It acts on output images only, so it trains any network (CARN, EdgeSR, FastSR, the colorizer's
RGB planes) without hooks into its features. Shapes: images (B, C, H, W) float, masks
(B, 1, H, W) bool, correspondences (B, 2, H, W) float x / y pixels of t + 1, validity
(B, 1, H, W) bool.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from kornia.feature import harris_response
from torch import nn

from lidarenh.errors import ConfigError
from lidarenh.preprocess.colour import compose_rgb
from lidarenh.preprocess.paper import DEFAULT_GAMMA

GAMMA = DEFAULT_GAMMA  # the detector's brightening
EPS = 1e-6


def detector_image(image: torch.Tensor, mask: torch.Tensor, gamma: float = GAMMA) -> torch.Tensor:
    """(B, C, H, W) float -> the same in [0, 1]: each image over its valid pixels' 99th
    percentile (detached: a scale, not a target), clamped, ``** (1 / gamma)``; 0 off `mask`."""
    valid = mask.expand_as(image)
    scales = []
    for img, ok in zip(image.detach(), valid, strict=True):
        values = img[ok].float()
        if values.numel() == 0:
            scales.append(image.new_tensor(1.0))
            continue
        k = max(1, int(round(0.99 * values.numel())))
        scales.append(values.kthvalue(k).values.clamp_min(EPS))
    scale = torch.stack(scales).view(-1, 1, 1, 1).to(image.dtype)
    x = (image / scale).clamp(0.0, 1.0)
    return (x + EPS) ** (1.0 / gamma) * valid


def corner_map(image: torch.Tensor) -> torch.Tensor:
    """(B, C, H, W) detector image -> (B, C, H, W) Harris response, >= 0 (corners only)."""
    return torch.relu(harris_response(image))


def sample_at(values: torch.Tensor, xy: torch.Tensor) -> torch.Tensor:
    """(B, C, H, W) `values` bilinearly sampled at (B, 2, h, w) pixel x / y -> (B, C, h, w)."""
    h, w = values.shape[-2:]
    gx = 2.0 * xy[:, 0] / max(w - 1, 1) - 1.0
    gy = 2.0 * xy[:, 1] / max(h - 1, 1) - 1.0
    grid = torch.stack([gx, gy], dim=-1)  # (B, h, w, 2)
    return F.grid_sample(values, grid, mode="bilinear", padding_mode="zeros", align_corners=True)


def near_max(values: torch.Tensor, radius: tuple[int, int]) -> torch.Tensor:
    """(B, C, H, W) -> the largest value within (rows, columns) `radius` of each pixel."""
    ry, rx = radius
    return F.max_pool2d(values, (2 * ry + 1, 2 * rx + 1), stride=1, padding=(ry, rx))


def repeatability_term(resp_a: torch.Tensor, resp_b: torch.Tensor, match_xy: torch.Tensor,
                       match_valid: torch.Tensor, radius: tuple[int, int] = (3, 3)) -> torch.Tensor:
    """Soft repeatability loss over the corresponding pixels (the judge's rule, smoothed).

    With q = log1p(response / mean response of both images): a corner of t whose match in
    t + 1 has no corner within `radius` pixels costs ``relu(q_t - max q_t+1 near the match)``,
    and a corner of t + 1 without one near its pixel in t costs the same the other way; corners
    a few pixels apart (within the judge's 3 px) cost nothing.
    """
    valid = match_valid.expand_as(resp_a).to(resp_a.dtype)
    if valid.sum() == 0:
        return resp_a.sum() * 0.0
    scale = 0.5 * (resp_a.mean(dim=(-2, -1), keepdim=True)
                   + resp_b.mean(dim=(-2, -1), keepdim=True)) + EPS
    q_a, q_b = torch.log1p(resp_a / scale), torch.log1p(resp_b / scale)
    missed_in_b = torch.relu(q_a - sample_at(near_max(q_b, radius), match_xy))
    missed_in_a = torch.relu(sample_at(q_b, match_xy) - near_max(q_a, radius))
    return ((missed_in_b + missed_in_a) * valid).sum() / valid.sum()


def pick_pixels(weight: torch.Tensor, match_valid: torch.Tensor, samples: int,
                generator: torch.Generator | None = None) -> list[torch.Tensor]:
    """Per image, up to `samples` flat indices of corresponding pixels, drawn without
    replacement with probability ``weight + mean weight`` (B, 1, H, W) (detached)."""
    picks = []
    for wt, ok in zip(weight.detach().flatten(1), match_valid.flatten(1), strict=True):
        n = int(ok.sum())
        if n < 2:
            picks.append(torch.zeros(0, dtype=torch.long, device=weight.device))
            continue
        p = (wt + wt[ok].mean() + EPS) * ok
        picks.append(torch.multinomial(p.float(), min(samples, n), generator=generator))
    return picks


def patch_descriptors(image: torch.Tensor, xy: torch.Tensor, patch: int) -> torch.Tensor:
    """(C, H, W) image, (N, 2) pixel x / y -> (N, C * patch^2) mean-free unit descriptors."""
    r = torch.arange(patch, device=image.device, dtype=image.dtype) - (patch - 1) / 2
    dy, dx = torch.meshgrid(r, r, indexing="ij")
    offsets = torch.stack([dx.reshape(-1), dy.reshape(-1)], dim=-1)  # (P, 2)
    where = xy[:, None, :] + offsets[None]  # (N, P, 2)
    grid_xy = where.permute(2, 0, 1)[None]  # (1, 2, N, P)
    values = sample_at(image[None], grid_xy)[0]  # (C, N, P)
    desc = values.permute(1, 0, 2).reshape(len(xy), -1)  # (N, C * P)
    desc = desc - desc.mean(dim=1, keepdim=True)
    return desc / desc.norm(dim=1, keepdim=True).clamp_min(EPS)


def descriptor_term(img_a: torch.Tensor, img_b: torch.Tensor, picks: list[torch.Tensor],
                    match_xy: torch.Tensor, patch: int, temperature: float) -> torch.Tensor:
    """Symmetric InfoNCE of the picked pixels' patch descriptors at t and their matches."""
    losses = []
    w = img_a.shape[-1]
    for i, flat in enumerate(picks):
        if len(flat) < 2:
            continue
        xy_a = torch.stack([flat % w, flat // w], dim=1).to(img_a.dtype)  # (N, 2)
        xy_b = match_xy[i].flatten(1)[:, flat].T  # (N, 2)
        logits = patch_descriptors(img_a[i], xy_a, patch) @ patch_descriptors(
            img_b[i], xy_b, patch).T / temperature  # (N, N)
        target = torch.arange(len(flat), device=logits.device)
        losses.append(0.5 * (F.cross_entropy(logits, target) + F.cross_entropy(logits.T, target)))
    return torch.stack(losses).mean() if losses else img_a.sum() * 0.0


class RepeatabilityObjective(nn.Module):
    """The two terms on a pair of enhanced images (see the module docstring).

    Args:
        samples: corresponding pixels per image pair in the descriptor term.
        patch: descriptor patch edge (pixels, odd).
        temperature: InfoNCE temperature.
        gamma: the detector's brightening (lidarenh.preprocess.paper).
        radius_px: a corner counts as found again within this many native pixels (the
            judge's 3 px), times the images' (row, column) `factors` over native.
    """

    def __init__(self, samples: int = 128, patch: int = 7, temperature: float = 0.1,
                 gamma: float = GAMMA, radius_px: int = 3) -> None:
        super().__init__()
        if patch < 1 or patch % 2 == 0:
            raise ValueError(f"patch must be a positive odd number of pixels, not {patch}")
        if samples < 2 or temperature <= 0:
            raise ValueError(f"expected samples >= 2 and temperature > 0, found {samples}, "
                             f"{temperature}")
        self.samples, self.patch, self.temperature, self.gamma = samples, patch, temperature, gamma
        self.radius_px = int(radius_px)

    def forward(self, sr_a: torch.Tensor, sr_b: torch.Tensor, mask_a: torch.Tensor,
                mask_b: torch.Tensor, match_xy: torch.Tensor, match_valid: torch.Tensor,
                descriptors: bool = True, factors: tuple[int, int] = (1, 1),
                as_detected: bool = False) -> dict[str, torch.Tensor]:
        """{"repeatability": scalar, "descriptor": scalar} of enhanced images of t and t + 1;
        `as_detected`: the images are already in [0, 1] as the detector sees them (the
        colorizer's sRGB), only masked, not scaled and brightened by :func:`detector_image`."""
        if sr_a.shape != sr_b.shape or match_xy.shape[-2:] != sr_a.shape[-2:]:
            raise ValueError(f"expected images and correspondences of one size, found "
                             f"{tuple(sr_a.shape)}, {tuple(sr_b.shape)}, {tuple(match_xy.shape)}")
        if as_detected:
            img_a, img_b = sr_a * mask_a, sr_b * mask_b
        else:
            img_a = detector_image(sr_a, mask_a, self.gamma)
            img_b = detector_image(sr_b, mask_b, self.gamma)
        resp_a, resp_b = corner_map(img_a), corner_map(img_b)
        valid = match_valid & mask_a
        radius = (self.radius_px * factors[0], self.radius_px * factors[1])
        out = {"repeatability": repeatability_term(resp_a, resp_b, match_xy, valid, radius)}
        if descriptors:
            picks = pick_pixels(resp_a.mean(1, keepdim=True), valid, self.samples)
            out["descriptor"] = descriptor_term(img_a, img_b, picks, match_xy, self.patch,
                                                self.temperature)
        return out


PAIR_KEYS = ("lr_next", "hr_next", "match_xy", "match_valid")  # what FramePairs adds
COLOUR_PAIR_KEYS = ("luminance_next", "mask_next", "match_xy", "match_valid")  # ColourFramePairs
OBJECTIVE_SCALES = ("sampler", "training")  # the images the objective scores


def check_pair_batch(batch: dict, keys: tuple[str, ...] = PAIR_KEYS) -> None:
    """ConfigError when an objective weight is set but the batch is not a frame pair."""
    missing = [k for k in keys if k not in batch]
    if missing:
        raise ConfigError(
            "the repeatability / descriptor weights need consecutive-frame batches: set "
            f"data.pairs: true (the batch lacks {', '.join(missing)})"
        )


def output_mask(lr_mask: torch.Tensor, factors: tuple[int, int]) -> torch.Tensor:
    """(B, 1, h, w) LR validity -> (B, 1, h*ky, w*kx) bool: the output pixels the sampler keeps
    (SR outputs are masked by the nearest-upsampled validity, lidarenh.sampling.enhance)."""
    ky, kx = factors
    return lr_mask.repeat_interleave(ky, dim=-2).repeat_interleave(kx, dim=-1)


def upsample_matches(match_xy: torch.Tensor, match_valid: torch.Tensor,
                     factors: tuple[int, int]) -> tuple[torch.Tensor, torch.Tensor]:
    """Correspondences of native pixels -> those of the (ky, kx)-upsampled images.

    Output pixel (ky * y + j, kx * x + i) of frame t lies at (kx * x_b + i, ky * y_b + j) in
    t + 1's upsampled image, (x_b, y_b) the native match of (x, y): the sub-pixel offset is
    carried over (the motion is locally a shift). (B, 2, H, W), (B, 1, H, W) ->
    (B, 2, ky H, kx W), (B, 1, ky H, kx W).
    """
    ky, kx = factors
    xy = match_xy.repeat_interleave(ky, dim=-2).repeat_interleave(kx, dim=-1)
    h, w = xy.shape[-2:]
    i = torch.arange(w, device=xy.device, dtype=xy.dtype) % kx
    j = torch.arange(h, device=xy.device, dtype=xy.dtype) % ky
    up = torch.stack([kx * xy[:, 0] + i, ky * xy[:, 1] + j[:, None]], dim=1)
    return up, output_mask(match_valid, factors)


def enhanced_pair(enhance, batch: dict, factors: tuple[int, int], scale: str = "sampler"):
    """The enhanced images of a pair batch (FramePairs), their masks and correspondences.

    Args:
        enhance: the network, (B, 1, h, w) -> (B, 1, ky h, kx w).
        scale: "sampler": the outputs of the native scans t and t + 1 (what the sampler
            detects keypoints on); "training": the outputs of their degraded inputs (native
            size, a quarter of the pixels at 2x).

    Returns:
        (image t, image t + 1), (mask t, mask t + 1), (match_xy, match_valid), and the
        images' (row, column) factors over native pixels.
    """
    check_pair_batch(batch)
    if scale == "sampler":
        images = enhance(batch["hr"]), enhance(batch["hr_next"])
        masks = output_mask(batch["hr_mask"], factors), output_mask(batch["hr_mask_next"], factors)
        matches = upsample_matches(batch["match_xy"], batch["match_valid"], factors)
        return images, masks, matches, factors
    images = enhance(batch["lr"]), enhance(batch["lr_next"])
    masks = output_mask(batch["lr_mask"], factors), output_mask(batch["lr_mask_next"], factors)
    return images, masks, (batch["match_xy"], batch["match_valid"]), (1, 1)


def colourized_pair(net, batch: dict, chroma: torch.Tensor):
    """The colour images the sampler detects on, for a colour pair batch
    (lidarenh.data.colour_pairs.ColourFramePairs), as :func:`enhanced_pair` gives SR ones.

    Args:
        net: the colorizer, what it sees (B, 1, H, W) -> (B, 2, H, W) chroma.
        chroma: its chroma of frame t (already computed for the pixel loss).

    Returns:
        (sRGB t, sRGB t + 1) of each frame's L and chroma, (mask t, mask t + 1) and
        (match_xy, match_valid); score them with ``as_detected=True``: the sampler's detectors
        run on every plane of the 8-bit colour image (lidarenh.sampling.keypoints).
    """
    check_pair_batch(batch, COLOUR_PAIR_KEYS)
    chroma_next = net(batch.get("net_input_next", batch["luminance_next"]))
    images = (compose_rgb(batch["luminance"], chroma),
              compose_rgb(batch["luminance_next"], chroma_next))
    return images, (batch["mask"], batch["mask_next"]), (batch["match_xy"], batch["match_valid"])


def weighted_terms(terms: dict[str, torch.Tensor], repeatability_weight: float,
                   descriptor_weight: float) -> torch.Tensor:
    """The objective's loss: its terms (:meth:`RepeatabilityObjective.forward`) weighted."""
    return (repeatability_weight * terms["repeatability"]
            + descriptor_weight * terms.get("descriptor", 0.0))
