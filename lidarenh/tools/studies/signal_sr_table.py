"""Signal x2 SR on held-out real images: lidar-trained vs camera-pretrained vs interpolation.

    python eval/studies/signal_sr_table.py [--model checkpoints/reference/sr-signal-x2.ckpt]
        [--camera ../shared/weights/carn_m-div2k.pth] [--sets test|validation]

Scores, with ``lidarenh.training.sr_quality.score_scan`` as eval/sr_quality.py does (HR = the
real image, LR = its area x2 degradation, every method on the same LR): the lidar-trained
reference model, the camera-pretrained CARN-M (DIV2K, run in the paper's 8-bit domain), bicubic
and nearest, on the scans the reference config never saw and that were never used to choose
anything: TIERS OS0-128 images 250-299 and BALM scans 60-69 (``TEST_SETS``). PSNR and SSIM are in
lidarenh's signal units (log1p, 8192 photons = 1; both checkpoints share them, checked), MAE in
photon counts. Pooled as sr_quality pools: mean PSNR/SSIM over images, pixel-weighted MAE.
Prints one markdown table (method | set | PSNR | SSIM | MAE) and the reference model's gain
over the better of bicubic and nearest.

``--sets validation`` scores the same way the validation part of the hold-out
(``VALIDATION_SETS``: TIERS 200-224, BALM 52-57, lab-bag scan 1), the scans every setting is
chosen on; the test sets are scored once, for the model chosen there.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError, fail
from lidarenh.training.sr_quality import open_scan, score_scan

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT.parent / "shared" / "data"
REFERENCE = ROOT / "checkpoints" / "reference" / "sr-signal-x2.ckpt"
CAMERA = ROOT.parent / "shared" / "weights" / "carn_m-div2k.pth"
TIERS = f"{DATA}/real/tiers-os0-128-signal-png?channel=signal&scale=256"
BALM = f"{DATA}/real/balm-os0-64-70scans"
TEST_SETS = {  # set name -> sr_quality items; = the test part of the config's data.holdout
    "TIERS 250-299": [f"{TIERS}:{i}" for i in range(250, 300)],
    "BALM 60-69": [f"{BALM}:{i}" for i in range(60, 70)],
}
VALIDATION_SETS = {  # = the validation part of data.holdout: choose settings on these only
    "TIERS 200-224": [f"{TIERS}:{i}" for i in range(200, 225)],
    "BALM 52-57": [f"{BALM}:{i}" for i in range(52, 58)],
    "lab 1": [f"{DATA}/bags/os0-128-lab-2scans:1"],
}
SETS = {"test": TEST_SETS, "validation": VALIDATION_SETS}
METHODS = ("reference (lidar-trained)", "CARN-M (camera, DIV2K)", "bicubic", "nearest")


def score_sets(model: Path, camera: Path, sets: dict[str, list[str]]) -> dict:
    """set name -> method -> list of (PSNR dB, SSIM, MAE photons, valid pixels), one per image;
    no CARN-M rows when `camera` is None."""
    nets = {}
    for method, path in zip(METHODS[:2], (model, camera), strict=True):
        if path is None:
            continue
        net, info, _ = load_checkpoint(path, expected_kind="sr", scale=2)
        nets[method] = (net, info)
    units = {str(info["normalization"]) + info.get("degradation", "area")
             for _, info in nets.values()}
    if len(units) != 1:
        raise fail(camera, "the reference's signal units and degradation",
                   f"another domain ({sorted(units)})")
    scores = {}
    for name, items in sets.items():
        scores[name] = {m: [] for m in METHODS if m in nets or m in METHODS[2:]}
        for item in items:
            frame = open_scan(item)
            for method, (net, info) in nets.items():
                per = score_scan(net, info, frame)
                scores[name][method].append(per["sr"][:4])
            for method in METHODS[2:]:  # the same LR for every checkpoint: take the last one's
                scores[name][method].append(per[method][:4])
    return scores


def pooled(rows: list[tuple]) -> tuple[float, float, float]:
    """(mean PSNR, mean SSIM, pixel-weighted MAE) of per-image rows."""
    v = np.array(rows, dtype=np.float64)
    return float(v[:, 0].mean()), float(v[:, 1].mean()), float(np.average(v[:, 2], weights=v[:, 3]))


def table(scores: dict) -> tuple[str, dict]:
    """(markdown table, {set or "pooled": {method: (PSNR, SSIM, MAE)}})."""
    methods = [m for m in METHODS if m in next(iter(scores.values()))]
    sets = dict(scores) | {"pooled": {m: [r for s in scores.values() for r in s[m]]
                                      for m in methods}}
    numbers = {name: {m: pooled(rows[m]) for m in methods} for name, rows in sets.items()}
    lines = ["| method | held-out set | images | PSNR dB | SSIM | MAE photons |",
             "|---|---|---|---|---|---|"]
    for name, by_method in numbers.items():
        for m, (psnr, ssim, mae) in by_method.items():
            lines.append(f"| {m} | {name} | {len(sets[name][m])} | {psnr:.2f} | {ssim:.4f} "
                         f"| {mae:.1f} |")
    return "\n".join(lines), numbers


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=REFERENCE)
    parser.add_argument("--camera", type=Path, default=CAMERA,
                        help="the camera-pretrained weights; 'none' leaves CARN-M out")
    parser.add_argument("--sets", choices=tuple(SETS), default="test",
                        help="the held-out test scans (default) or the validation scans")
    args = parser.parse_args(argv)
    torch.set_num_threads(min(2, torch.get_num_threads()))
    try:
        camera = None if str(args.camera) == "none" else args.camera
        text, numbers = table(score_sets(args.model, camera, SETS[args.sets]))
    except LidarEnhError as exc:
        print(f"signal_sr_table: error: {exc}", file=sys.stderr)
        return 2
    print(text)
    for name, by_method in numbers.items():
        best = max(by_method["bicubic"][0], by_method["nearest"][0])
        ref = by_method[METHODS[0]][0]
        versus = f", {ref - by_method[METHODS[1]][0]:+.2f} dB over CARN-M" if camera else ""
        print(f"{name}: reference {ref - best:+.2f} dB over the better of bicubic and "
              f"nearest{versus}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
