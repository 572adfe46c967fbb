"""Per-scan quality of an SR checkpoint against bicubic and nearest upsampling.

Self-supervised like training: HR = the real full scan of the checkpoint's channel, LR =
degrade(HR) with the checkpoint's degradation, then the network (full 360 degrees, wrap-around
in azimuth) and the interpolations are scored on the valid HR pixels: PSNR and SSIM in
normalised units, MAE in sensor units (metres for range), and for range the Chamfer distance
and flying share of the SR cloud (:mod:`lidarenh.training.cloud_metrics`). Shared by
``eval/sr_quality.py`` (the per-scan table), the signal SR study, the SR error budget and the
int8 benchmark, which score scans the same way.
"""

from __future__ import annotations

import numpy as np
import torch

from lidarenh.data.store import channel_valid
from lidarenh.errors import LidarEnhError
from lidarenh.io.images import ImageFolder, ImageScan, parse_image_source
from lidarenh.io.paths import split_query
from lidarenh.io.sources import open_recording
from lidarenh.nets.carn import upsample_image
from lidarenh.nets.tiled import upsample_wrapped
from lidarenh.preprocess.degrade import crop_to_multiple, degrade
from lidarenh.preprocess.normalize import ChannelNorm
from lidarenh.training.cloud_metrics import scan_cloud_scores
from lidarenh.training.metrics import masked_mae, masked_psnr, masked_ssim

METHODS = ("sr", "bicubic", "nearest")


def upsampled(net, info: dict, frame) -> dict:
    """One scan degraded and upsampled as the checkpoint was trained: ``preds`` (method ->
    (1, 1, H, W) normalised), ``hr`` (1, 1, H, W) normalised and ``hr_mask`` bool, ``lr``
    normalised and ``lr_mask`` (1, 1, h, w), ``keep`` (H, W) bool (the output pixels whose LR
    pixel has a return: what a user gets), the cropped sensor-unit ``image`` and ``valid``
    (H, W), ``factors`` and ``norm``."""
    channel, scale = info["channel"], int(info["scale"])
    factors = tuple(info.get("factors", (scale, scale)))
    norm = ChannelNorm.from_dict(info["normalization"])
    image, valid = (torch.from_numpy(a) for a in scan_channel(frame, channel))
    image, valid = crop_to_multiple(image, factors), crop_to_multiple(valid, factors)
    hr_mask = valid[None, None]
    lr, lr_mask = degrade(image[None, None] * hr_mask, hr_mask, scale,
                          info.get("degradation", "area"))
    hr, lr = norm(image, valid)[None, None], norm(lr)
    with torch.inference_mode():
        preds = {"sr": upsample_wrapped(net, lr, factors)}
    preds |= {m: upsample_image(lr, factors, m) for m in METHODS[1:]}
    keep = upsample_image(lr_mask.float(), factors, "nearest")[0, 0] > 0.5
    return dict(preds=preds, hr=hr, hr_mask=hr_mask, lr=lr, lr_mask=lr_mask, keep=keep,
                image=image, valid=valid, factors=factors, norm=norm)


def score_scan(net, info: dict, frame) -> dict[str, tuple]:
    """method -> (PSNR dB, SSIM, MAE sensor units, valid pixels, Chamfer m, flying share,
    SR points) on one scan; the last three NaN, NaN, 0 for channels other than range."""
    up = upsampled(net, info, frame)
    preds, hr, hr_mask, keep = up["preds"], up["hr"], up["hr_mask"], up["keep"]
    image, valid, norm, channel = up["image"], up["valid"], up["norm"], info["channel"]
    count = int(valid.sum())
    scores = {}
    for m, p in preds.items():
        cloud = {"chamfer_m": float("nan"), "flying": float("nan"), "points": 0}
        if channel == "range" and frame.geometry is not None:  # image folders have none
            cloud = scan_cloud_scores(norm.inverse(p)[0, 0].numpy(), keep.numpy(),
                                      image.numpy(), valid.numpy(), frame.geometry)
        scores[m] = (float(masked_psnr(p, hr, hr_mask)), float(masked_ssim(p, hr, hr_mask)),
                     float(masked_mae(norm.inverse(p), norm.inverse(hr), hr_mask)), count,
                     cloud["chamfer_m"], cloud["flying"], cloud["points"])
    return scores


def scan_channel(scan, channel: str) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) float32 image and (H, W) bool validity of `channel` in a LidarFrame or an
    ImageScan (one image of a folder of lidar images)."""
    if isinstance(scan, ImageScan):
        return scan.image(channel)
    return np.ascontiguousarray(scan.channel(channel), np.float32), channel_valid(scan, channel)


def open_scan(item: str):
    """The scan of ``RECORDING:SCAN``, or the image of ``DIR?channel=C&scale=S:INDEX``."""
    path, _, index = item.rpartition(":")
    if not index.strip().lstrip("-").isdigit():
        raise LidarEnhError(f"{item}: expected RECORDING:SCAN with a scan number")
    images = parse_image_source(path)
    if images is not None:
        return ImageFolder(images).scan(int(index))
    return open_recording(path)[int(index)]


def scan_name(item: str) -> str:
    """``NAME:SCAN`` of an item, its folders and any ``?channel=...`` query left out."""
    path, _, index = item.rpartition(":")
    return f"{split_query(path)[0].name}:{index}"
