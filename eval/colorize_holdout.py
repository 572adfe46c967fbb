"""Per-scan colorization scores of a checkpoint on held-out scans, against both baselines.

    python eval/colorize_holdout.py CKPT ../shared/data/bags/os1-128-city-3scans.bag:2 \
        ../shared/data/bags/os0-128-lab-2scans:1 [--panels DIR]

For every RECORDING:SCAN it prints, in Lab units over the scan's valid pixels: chroma L1 of
the network, of grey (zero chroma) and of the checkpoint's mean training chroma, their ratio,
the a-channel (near-IR) error alone, colourfulness of prediction and target, and the spatial
coherence = chroma roughness / roughness of the same colours shuffled over the scan (1 = noise;
see lidarenh.training.colour_metrics). ``--panels`` writes input | prediction | target PNGs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("scans", nargs="+", help="RECORDING:SCAN")
    parser.add_argument("--panels", default=None, help="folder for side-by-side PNGs")
    args = parser.parse_args(argv)

    import cv2
    import numpy as np
    import torch

    from lidarenh.checkpoint import load_checkpoint
    from lidarenh.errors import LidarEnhError
    from lidarenh.io.sources import open_recording
    from lidarenh.preprocess.colour import ColourSpec, colourfulness, compose_rgb, pseudo_colour
    from lidarenh.training.colorize import colour_panel
    from lidarenh.training.colour_metrics import chroma_l1, chroma_roughness, noise_roughness

    try:
        net, info, _ = load_checkpoint(args.checkpoint, expected_kind="colorize")
    except LidarEnhError as exc:
        print(f"colorize_holdout: error: {exc}", file=sys.stderr)
        return 2
    spec = ColourSpec(**info["spec"])
    mean = torch.tensor(info["mean_chroma"]).view(1, 2, 1, 1)
    head = (f"{'scan':34} {'L':>5} {'l1':>6} {'grey':>6} {'mean':>6} {'ratio':>6} {'a l1':>6} "
            f"{'a mean':>6} {'b l1':>6} {'b mean':>6} {'colour':>6} {'target':>6} {'coher':>6} "
            f"{'c tgt':>6}")
    print(head)
    totals = {"l1": 0.0, "mean": 0.0}
    for item in args.scans:
        path, _, index = item.rpartition(":")
        frame = open_recording(path)[int(index)]
        pc = pseudo_colour(frame, spec)
        lum, target = pc.luminance[None], pc.chroma[None]
        mask = pc.valid[None, None]
        with torch.inference_mode():
            pred = net(lum)
        base = mean.expand_as(target) * mask
        row = {
            "l1": chroma_l1(pred, target, mask), "grey": chroma_l1(0 * target, target, mask),
            "mean": chroma_l1(base, target, mask),
            "a": chroma_l1(pred[:, :1], target[:, :1], mask),
            "a_mean": chroma_l1(base[:, :1], target[:, :1], mask),
            "b": chroma_l1(pred[:, 1:], target[:, 1:], mask),
            "b_mean": chroma_l1(base[:, 1:], target[:, 1:], mask),
            "colour": colourfulness(compose_rgb(lum, pred), mask),
            "target": colourfulness(compose_rgb(lum, target), mask),
            "coher": chroma_roughness(pred, mask) / noise_roughness(pred, mask),
            "c_tgt": chroma_roughness(target, mask) / noise_roughness(target, mask),
        }
        r = {k: float(v) for k, v in row.items()}
        totals["l1"] += r["l1"]
        totals["mean"] += r["mean"]
        name = f"{Path(path).name}:{index}"
        print(f"{name:34} {pc.luminance_channel[:5]:>5} {r['l1']:6.2f} {r['grey']:6.2f} "
              f"{r['mean']:6.2f} {r['l1'] / r['mean']:6.3f} {r['a']:6.2f} {r['a_mean']:6.2f} "
              f"{r['b']:6.2f} {r['b_mean']:6.2f} {r['colour']:6.1f} {r['target']:6.1f} "
              f"{r['coher']:6.3f} {r['c_tgt']:6.3f}")
        if args.panels:
            out = Path(args.panels)
            out.mkdir(parents=True, exist_ok=True)
            panel = colour_panel(lum, pred, target, mask)  # (3, H, 3W)
            data = np.rint(panel.permute(1, 2, 0).numpy() * 255).astype(np.uint8)
            cv2.imwrite(str(out / f"{Path(path).name.split('.')[0]}_{index}_panel.png"),
                        cv2.cvtColor(data, cv2.COLOR_RGB2BGR))
    print(f"mean over scans: l1 / mean-baseline = {totals['l1'] / totals['mean']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
