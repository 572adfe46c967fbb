"""Per-scan quality of an SR checkpoint against bicubic and nearest upsampling.

    python eval/sr_quality.py CKPT RECORDING:SCAN [RECORDING:SCAN ...]
    python eval/sr_quality.py CKPT "IMAGE_DIR?channel=signal&scale=256:INDEX" (a folder of lidar
        images, e.g. ../shared/data/real/tiers-os0-128-signal-png, see lidarenh.io.images)
    python eval/sr_quality.py checkpoints/sr/carn_x2_range/checkpoints/last.ckpt \\
        ../shared/data/bags/os1-128-city-3scans.bag:2 ../shared/data/bags/os0-128-lab-2scans:1

Self-supervised like training: HR = the real full scan of the checkpoint's channel, LR =
degrade(HR) with the checkpoint's degradation, then the network (full 360 degrees, wrap-around
in azimuth) and the interpolations are scored on the valid HR pixels: PSNR and SSIM in
normalised units, MAE in sensor units (metres for range). For range, the SR and real clouds
(xyz along the real scan's rays) are compared too (lidarenh.training.cloud_metrics): symmetric
Chamfer distance in metres and the share of flying points (farther than 0.1 m and 1 % of their
range from every real point); the SR cloud is every output pixel whose LR pixel has a return.
The last row pools all scans (pixel-weighted MAE, mean PSNR/SSIM/Chamfer, flying share over all
SR points, as val/* in training). A scan whose channel lies far outside the checkpoint's training
values (lidarenh.sampling.units, e.g. KITTI remission for a photon-count model) stops the run
before scoring, in one sentence, unless ``--allow-unit-mismatch``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError
from lidarenh.sampling.units import unit_mismatch
from lidarenh.training.sr_quality import METHODS, open_scan, scan_channel, scan_name, score_scan


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("scans", nargs="+", help="RECORDING:SCAN (0-based scan number), or "
                        "IMAGE_DIR?channel=C&scale=S:INDEX")
    parser.add_argument("--allow-unit-mismatch", action="store_true",
                        help="score scans far outside the model's training values (the "
                        "figures then measure the unit mismatch); by default such a scan "
                        "stops the run before scoring")
    args = parser.parse_args(argv)
    torch.set_num_threads(min(2, torch.get_num_threads()))
    try:
        net, info, _ = load_checkpoint(args.checkpoint, expected_kind="sr")
        rows = []
        for item in args.scans:
            frame = open_scan(item)
            channel = info["channel"]  # a scan far outside the training values: said first
            image, valid = scan_channel(frame, channel)  # a LidarFrame or an ImageScan
            mismatch = unit_mismatch(info, image, valid, recording=item, model=args.checkpoint)
            if mismatch and not args.allow_unit_mismatch:
                raise LidarEnhError(f"{mismatch}; nothing scored (--allow-unit-mismatch "
                                    f"scores it anyway)")
            if mismatch:
                print(f"warning: {mismatch}", file=sys.stderr)
            rows.append((scan_name(item), score_scan(net, info, frame)))
    except LidarEnhError as exc:
        print(f"sr_quality: error: {exc}", file=sys.stderr)
        return 2
    unit = "m" if info["channel"] == "range" else "units"
    print(f"{info['channel']} x{info['scale']} ({info.get('degradation', 'area')}), "
          f"checkpoint {args.checkpoint}")
    print(f"{'scan':44} {'method':8} {'PSNR dB':>8} {'SSIM':>7} {'MAE ' + unit:>10} "
          f"{'dPSNR':>7} {'dMAE %':>7} {'Chamfer m':>9} {'flying %':>8}")
    pooled = {m: [] for m in METHODS}
    for name, scores in rows:
        for m in METHODS:
            pooled[m].append(scores[m])
        _print_rows(name, scores)
    totals = {}
    for m, values in pooled.items():
        v = np.array(values)
        points = v[:, 6] if v[:, 6].sum() > 0 else np.ones(len(v))
        totals[m] = (v[:, 0].mean(), v[:, 1].mean(), np.average(v[:, 2], weights=v[:, 3]), 0,
                     v[:, 4].mean(), np.average(v[:, 5], weights=points), 0)
    _print_rows("all (mean; MAE pixel-weighted)", totals)
    return 0


def _print_rows(name: str, scores: dict) -> None:
    base_psnr, _, base_mae = scores["bicubic"][:3]
    for m in METHODS:
        psnr, ssim, mae, _, chamfer, flying, _ = scores[m]
        gain = f"{psnr - base_psnr:+7.2f}" if m != "bicubic" else f"{'':7}"
        less = f"{100 * (1 - mae / base_mae):+7.1f}" if m != "bicubic" else f"{'':7}"
        print(f"{name[:44]:44} {m:8} {psnr:8.2f} {ssim:7.4f} {mae:10.4f} {gain} {less} "
              f"{chamfer:9.4f} {100 * flying:8.3f}")


if __name__ == "__main__":
    sys.exit(main())
