"""Where an SR checkpoint's squared error lies, and what a perfect choice among the window's
low-resolution depths would leave.

    python eval/studies/sr_error_budget.py CKPT RECORDING:SCAN [RECORDING:SCAN ...]
    python eval/studies/sr_error_budget.py checkpoints/reference/sr-range-x2.ckpt \\
        ../shared/data/bags/os1-128-city-3scans.bag:1

The scan is degraded and upsampled exactly as eval/sr_quality.py does (PSNR there is over every
valid high-resolution pixel, in normalised units). Each valid HR pixel falls in one of three
classes by its low-resolution (LR) pixel:

- ``emitted``: the LR pixel has a return (the pixels a user gets: lidarenh upsample, the
  sampler);
- ``empty+``: the LR pixel is empty (too few returns in its block) but its 3 x 3 LR window
  has one (wrapping in azimuth);
- ``alone``: the whole 3 x 3 LR window is empty: no method that reads the LR image knows
  anything there.

For sr, bicubic, nearest, ``oracle`` (each pixel given whichever depth of its 3 x 3 LR
window is nearest the truth, 0 where the window is empty: a bound for any per-pixel choice
among those depths, which needs the answer) and ``ceiling`` (the truth itself wherever the
window has a return, 0 where it has none: the most a method that never invents a return in an
empty window can reach) it prints each class's share of the squared error
and mean squared error, the PSNR gain over bicubic, and how concentrated the emitted pixels'
error is (the share carried by their worst 1 %). The last rows pool the scans (mean gain).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import torch
import torch.nn.functional as F

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError
from lidarenh.nets.carn import upsample_image
from lidarenh.training.sr_quality import open_scan, scan_name, upsampled

CLASSES = ("emitted", "empty+", "alone")
METHODS = ("sr", "bicubic", "nearest", "oracle", "ceiling")
WORST = 0.01  # the worst share of emitted pixels whose error share is printed


def window_stack(lr: torch.Tensor, lr_mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(9, h, w) values and validity of each LR pixel's 3 x 3 window (columns wrap around,
    rows beyond the image are empty)."""
    value, valid = lr[0, 0], lr_mask[0, 0]
    value = F.pad(torch.cat([value[:, -1:], value, value[:, :1]], 1), (0, 0, 1, 1))
    valid = F.pad(torch.cat([valid[:, -1:], valid, valid[:, :1]], 1), (0, 0, 1, 1))
    h, w = lr.shape[-2:]
    shifts = [(dy, dx) for dy in range(3) for dx in range(3)]
    return (torch.stack([value[dy:dy + h, dx:dx + w] for dy, dx in shifts]),
            torch.stack([valid[dy:dy + h, dx:dx + w] for dy, dx in shifts]))


def oracle(up: dict, window: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
    """(1, 1, H, W): each HR pixel's 3 x 3 LR window depth nearest the truth (0: none), of
    the :func:`window_stack` `window`."""
    values, valid = window
    factors = up["factors"]
    values = upsample_image(values[None], factors, "nearest")[0]
    valid = upsample_image(valid[None].float(), factors, "nearest")[0] > 0.5
    miss = torch.where(valid, (values - up["hr"][0, 0]).abs(), torch.full_like(values, np.inf))
    best = torch.gather(values, 0, miss.argmin(0, keepdim=True))
    return torch.where(valid.any(0, keepdim=True), best, torch.zeros_like(best))[None]


def pixel_classes(up: dict, window: tuple[torch.Tensor, torch.Tensor]) -> dict[str, torch.Tensor]:
    """class -> (H, W) bool of the valid HR pixels in it, by the :func:`window_stack`
    `window`."""
    near = upsample_image(window[1].any(0)[None, None].float(), up["factors"],
                          "nearest")[0, 0] > 0.5
    valid, keep = up["valid"], up["keep"]
    return {"emitted": valid & keep, "empty+": valid & ~keep & near,
            "alone": valid & ~keep & ~near}


def budget(up: dict) -> dict[str, dict]:
    """method -> {mse, per class (share, mse), worst (share of the emitted error carried by
    the worst WORST of the emitted pixels)}."""
    window = window_stack(up["lr"], up["lr_mask"])
    classes = pixel_classes(up, window)
    truth, valid = up["hr"][0, 0], up["valid"]
    ceiling = torch.where(classes["alone"], torch.zeros_like(truth), truth)[None, None]
    preds = dict(up["preds"], oracle=oracle(up, window), ceiling=ceiling)
    out = {}
    for method in METHODS:
        err = (preds[method][0, 0] - truth) ** 2
        total = float(err[valid].sum())
        row = {"mse": total / max(int(valid.sum()), 1)}
        for name, mask in classes.items():
            part = err[mask]
            row[name] = (float(part.sum()) / total if total else 0.0,
                         float(part.mean()) if part.numel() else 0.0)
        emitted = torch.sort(err[classes["emitted"]], descending=True).values
        worst = max(1, int(WORST * emitted.numel()))
        row["worst"] = float(emitted[:worst].sum() / emitted.sum()) if emitted.sum() > 0 else 0.0
        out[method] = row
    out["pixels"] = {name: int(mask.sum()) for name, mask in classes.items()}
    return out


def gain_db(rows: dict, method: str) -> float:
    """PSNR gain over bicubic of `method` (the PSNR of eval/sr_quality.py: peak 1)."""
    return 10.0 * np.log10(rows["bicubic"]["mse"] / max(rows[method]["mse"], 1e-20))


def print_scan(name: str, rows: dict) -> None:
    pixels = rows["pixels"]
    print(f"{name}: valid HR pixels " + ", ".join(f"{c} {pixels[c]}" for c in CLASSES))
    for method in METHODS:
        r = rows[method]
        parts = "  ".join(f"{c} {r[c][0]:6.3f} {r[c][1]:9.5f}" for c in CLASSES)
        print(f"  {method:8} {gain_db(rows, method):+7.2f} dB  mse {r['mse']:9.6f}  {parts}  "
              f"worst 1% emitted {r['worst']:.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("scans", nargs="+", help="RECORDING:SCAN (0-based scan number)")
    args = parser.parse_args(argv)
    torch.set_num_threads(min(2, torch.get_num_threads()))
    try:
        net, info, _ = load_checkpoint(args.checkpoint, expected_kind="sr")
        print(f"{info['channel']} x{info['scale']} ({info.get('degradation', 'area')}), "
              f"checkpoint {args.checkpoint}")
        print("per method: PSNR gain over bicubic, mse, then per class: share of the squared "
              "error and its mse (normalised units)")
        gains = {m: [] for m in METHODS}
        for item in args.scans:
            rows = budget(upsampled(net, info, open_scan(item)))
            print_scan(scan_name(item), rows)
            for m in METHODS:
                gains[m].append(gain_db(rows, m))
    except LidarEnhError as exc:
        print(f"sr_error_budget: error: {exc}", file=sys.stderr)
        return 2
    print("all (mean gain over bicubic): " + ", ".join(
        f"{m} {np.mean(g):+.2f} dB" for m, g in gains.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
