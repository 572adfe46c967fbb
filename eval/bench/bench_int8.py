"""int8 against float for SR checkpoints: file size, ms per frame (one thread) and held-out PSNR.

    python eval/bench/bench_int8.py CKPT [CKPT ...] --check-on RECORDING \
        --calibrate-on RECORDING[:A-B] ... \
        --scans RECORDING:SCAN|IMAGE_DIR?channel=C&scale=S:INDEX ... [--repeat 5]

Each checkpoint is exported in this run as float ONNX and as int8 (``lidarenh export
--quantize int8``: QDQ and QOperator, per-channel weights, MinMax calibration on the
``--calibrate-on`` recordings, which must be training data, not held-out scans; parity on
``--check-on``'s scan 0). Then:

* size: bytes of each model file;
* speed: ms per frame through lidarenh.runtime (as the sampler runs it) on ``--check-on``'s
  scan 0, one onnxruntime thread, the three graphs interleaved, best of ``--repeat``;
* quality: on every ``--scans`` item (held-out scans), HR = the real scan, LR = its
  degradation as in training (eval/sr_quality.py), PSNR in normalised units on the valid HR
  pixels of the float and int8 outputs and of bicubic; the drop is float - int8.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError
from lidarenh.export import export_checkpoint, model_input
from lidarenh.io.sources import open_recording
from lidarenh.nets.carn import upsample_image
from lidarenh.preprocess.degrade import crop_to_multiple, degrade
from lidarenh.preprocess.normalize import ChannelNorm
from lidarenh.quantize import Int8Settings
from lidarenh.runtime import ExportedModel
from lidarenh.training.metrics import masked_psnr
from lidarenh.training.sr_quality import open_scan, scan_channel, scan_name

VARIANTS = ("float", "int8 qdq", "int8 qoperator")


def export_variants(ckpt: str, args, out: Path) -> dict[str, Path]:
    """variant -> exported folder."""
    folders = {}
    for variant in VARIANTS:
        int8 = None if variant == "float" else Int8Settings(
            calibrate_on=tuple(args.calibrate_on), quant_format=variant.split()[1])
        folders[variant] = export_checkpoint(ckpt, "onnx", out / variant.replace(" ", "-"),
                                             check_on=args.check_on, int8=int8).out
    return folders


def held_out_psnr(models: dict[str, ExportedModel], info: dict, scan) -> dict[str, float]:
    """variant (and "bicubic") -> PSNR dB of one held-out scan, as eval/sr_quality.py scores."""
    scale = int(info["scale"])
    norm = ChannelNorm.from_dict(info["normalization"])
    image, valid = (torch.from_numpy(a) for a in scan_channel(scan, info["channel"]))
    factors = (scale, scale)
    image, valid = crop_to_multiple(image, factors), crop_to_multiple(valid, factors)
    mask = valid[None, None]
    lr, _ = degrade(image[None, None] * mask, mask, scale, info.get("degradation", "area"))
    hr, lr = norm(image, valid)[None, None], norm(lr)
    preds = {v: torch.from_numpy(m(lr.numpy())) for v, m in models.items()}
    preds["bicubic"] = upsample_image(lr, scale, "bicubic")
    return {v: float(masked_psnr(p, hr, mask)) for v, p in preds.items()}


def ms_per_frame(models: dict[str, ExportedModel], x: np.ndarray, repeat: int) -> dict:
    """variant -> best-of-`repeat` ms of one call on `x`, the variants interleaved."""
    best = dict.fromkeys(models, float("inf"))
    for model in models.values():
        model(x)  # warm-up
    for _ in range(repeat):
        for variant, model in models.items():
            t = time.perf_counter()
            model(x)
            best[variant] = min(best[variant], 1e3 * (time.perf_counter() - t))
    return best


def bench(ckpt: str, args, out: Path) -> None:
    folders = export_variants(ckpt, args, out)
    models = {v: ExportedModel(f, threads=1) for v, f in folders.items()}
    _, info, _ = load_checkpoint(ckpt, expected_kind="sr")
    x = model_input(open_recording(args.check_on)[0], "sr", info).numpy()
    ms = ms_per_frame(models, x, args.repeat)
    scores = [held_out_psnr(models, info, open_scan(item)) for item in args.scans]
    mean = {v: float(np.mean([s[v] for s in scores])) for v in scores[0]}
    for item, score in zip(args.scans, scores, strict=True):
        print(f"  {scan_name(item)}: " + ", ".join(f"{v} {db:.2f}" for v, db in score.items()))
    print(f"\n{ckpt} ({info['channel']} x{info['scale']}), input {list(x.shape)}, one thread; "
          f"held-out: {', '.join(scan_name(i) for i in args.scans)}")
    print("| model | bytes | ms/frame | held-out PSNR dB | drop vs float dB |")
    print("|---|---|---|---|---|")
    for v, folder in folders.items():
        size = (folder / "model.onnx").stat().st_size
        print(f"| {v} | {size} | {ms[v]:.1f} | {mean[v]:.3f} | {mean['float'] - mean[v]:+.3f} |")
    print(f"| bicubic | - | - | {mean['bicubic']:.3f} | {mean['float'] - mean['bicubic']:+.3f} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+")
    parser.add_argument("--check-on", required=True, metavar="RECORDING")
    parser.add_argument("--calibrate-on", nargs="+", required=True, metavar="RECORDING[:A-B]")
    parser.add_argument("--scans", nargs="+", required=True, metavar="ITEM")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    try:
        with tempfile.TemporaryDirectory(prefix="bench-int8-") as tmp:
            for i, ckpt in enumerate(args.checkpoints):
                bench(ckpt, args, Path(tmp) / str(i))
    except LidarEnhError as exc:
        print(f"bench_int8: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
