"""Per-scan colorization scores of a checkpoint on held-out scans, against both baselines.

    python eval/colorize_holdout.py CKPT ../shared/data/bags/os1-128-city-3scans.bag:2 \
        ../shared/data/bags/os0-128-lab-2scans:1 [--panels DIR]
    python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models.yaml [--panels DIR]

For every RECORDING:SCAN (or RECORDING: every scan) it prints, in Lab units over the scan's
valid pixels: chroma L1 of the network, of grey (zero chroma) and of the checkpoint's mean
training chroma, their ratio, the a (near-IR) and b (reflectivity) errors alone, colourfulness
of prediction and target, and the spatial coherence = chroma roughness / roughness of the same
colours shuffled over the scan (1 = noise; see lidarenh.training.colour_metrics), of the
prediction and of the target. ``--panels`` writes input | prediction | target PNGs.

A scan that lacks a channel the checkpoint's colour spec needs (near-IR, reflectivity, or the
luminance channel without a fallback) is skipped with one line saying why; when no scan is
left the exit status is 2.

``--leave-one-out CONFIG`` trains nothing: CONFIG (YAML) lists, per real recording, a
checkpoint that never saw it (eval/studies/train_leave_one_out.sh trains them)::

    recordings:
      - {name: city, recording: ../shared/data/bags/os1-128-city-3scans.bag,
         checkpoint: checkpoints/colorize/loo_city/checkpoints/last.ckpt}
      - {name: lab, recording: ../shared/data/bags/os0-128-lab-2scans, scans: [0, 1],
         checkpoint: checkpoints/colorize/loo_lab/checkpoints/last.ckpt}

and each recording is scored by its own model; the summary gives, per recording, the ratio
sum(l1) / sum(mean-baseline l1) over its scans.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.atomic import AtomicOutput

HEAD = (f"{'scan':34} {'L':>5} {'l1':>6} {'grey':>6} {'mean':>6} {'ratio':>6} {'a l1':>6} "
        f"{'a mean':>6} {'b l1':>6} {'b mean':>6} {'colour':>6} {'target':>6} {'coher':>6} "
        f"{'c tgt':>6}")


def parse_item(item: str) -> tuple[str, int | None]:
    """``RECORDING:SCAN`` -> (path, scan); ``RECORDING`` or ``RECORDING:`` -> (path, None)."""
    path, sep, index = item.rpartition(":")
    if sep and index.isdigit():
        return path, int(index)
    if sep and not index:
        return path, None
    return item, None


def load_model(checkpoint: str):
    """(net, ColourSpec, mean chroma (1, 2, 1, 1)) of a colorize checkpoint."""
    import torch

    from lidarenh.checkpoint import checkpoint_spec, load_checkpoint

    net, info, _ = load_checkpoint(checkpoint, expected_kind="colorize")
    mean = torch.tensor(info["mean_chroma"]).view(1, 2, 1, 1)
    return net, checkpoint_spec(info, checkpoint), mean


def score_scan(net, spec, mean, frame) -> tuple[dict, tuple]:
    """Scores (floats, Lab units) of one frame and the (lum, pred, target, mask) tensors.

    Raises LidarEnhError (from pseudo_colour) when the frame lacks a channel of the spec.
    """
    import torch

    from lidarenh.preprocess.colour import colourfulness, compose_rgb, pseudo_colour
    from lidarenh.training.colour_metrics import chroma_l1, chroma_roughness, noise_roughness

    pc = pseudo_colour(frame, spec)
    lum, target, mask = pc.luminance[None], pc.chroma[None], pc.valid[None, None]
    with torch.inference_mode():
        pred = net(pc.net_input[None])  # L, or what the spec says the network sees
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
    scores = {k: float(v) for k, v in row.items()}
    scores["L"] = pc.luminance_channel
    return scores, (lum, pred, target, mask)


def format_row(name: str, r: dict) -> str:
    return (f"{name:34} {r['L'][:5]:>5} {r['l1']:6.2f} {r['grey']:6.2f} {r['mean']:6.2f} "
            f"{r['l1'] / r['mean']:6.3f} {r['a']:6.2f} {r['a_mean']:6.2f} {r['b']:6.2f} "
            f"{r['b_mean']:6.2f} {r['colour']:6.1f} {r['target']:6.1f} {r['coher']:6.3f} "
            f"{r['c_tgt']:6.3f}")


def write_panel(folder: str, name: str, tensors: tuple) -> None:
    """input | prediction | target PNG of one scan in `folder` (written atomically)."""
    import cv2
    import numpy as np

    from lidarenh.training.colour_metrics import colour_panel

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    panel = colour_panel(*tensors)  # (3, H, 3W)
    data = np.rint(panel.permute(1, 2, 0).numpy() * 255).astype(np.uint8)
    with AtomicOutput(out / f"{name}_panel.png", overwrite=True, what="panel") as tmp:
        if not cv2.imwrite(str(tmp), cv2.cvtColor(data, cv2.COLOR_RGB2BGR)):
            raise fail(out, "a writable folder for panels", "a failed PNG write")


def frames_of(path: str, index: int | None, scans: list[int] | None = None):
    """Yield (name, panel file stem, frame or LidarEnhError) of the chosen scans."""
    from lidarenh.io.sources import open_recording

    recording = open_recording(path)  # a missing / unreadable recording raises: bad input
    chosen = [index] if index is not None else (scans if scans else range(len(recording)))
    stem = Path(path.rstrip("/")).name
    for i in chosen:
        names = f"{stem}:{i}", f"{stem.split('.')[0]}_{i}"
        if not 0 <= i < len(recording):
            yield *names, fail(path, f"a scan number below {len(recording)}", str(i))
            continue
        yield *names, recording[i]


def score_items(model, items, panels: str | None) -> list[dict]:
    """Print one row per scorable scan of `items` [(path, index, scans)]; skip the others."""
    net, spec, mean = model
    rows = []
    for path, index, scans in items:
        for name, panel_name, frame in frames_of(path, index, scans):
            try:
                if isinstance(frame, LidarEnhError):
                    raise frame
                row, tensors = score_scan(net, spec, mean, frame)
            except LidarEnhError as exc:
                print(f"skipping {name}: {exc}", file=sys.stderr)
                continue
            print(format_row(name, row))
            rows.append({"name": name, **row})
            if panels:
                write_panel(panels, panel_name, tensors)
    return rows


def leave_one_out(config: str, panels: str | None) -> list[tuple[str, list[dict]]]:
    """Score every recording of `config` with its own checkpoint; (name, rows) per recording."""
    try:
        entries = yaml.safe_load(Path(config).read_text())["recordings"]
        if not isinstance(entries, list) or not entries:
            raise TypeError
    except (OSError, yaml.YAMLError, TypeError, KeyError):
        raise fail(config, "a YAML mapping with a non-empty 'recordings' list", "something else")\
            from None
    results = []
    for entry in entries:
        if not isinstance(entry, dict) or not {"recording", "checkpoint"} <= set(entry):
            raise fail(config, "recordings entries with 'recording' and 'checkpoint'", entry)
        name = str(entry.get("name", Path(entry["recording"]).name))
        print(f"== {name}: {entry['checkpoint']}")
        print(HEAD)
        model = load_model(entry["checkpoint"])
        rows = score_items(model, [(entry["recording"], None, entry.get("scans"))], panels)
        results.append((name, rows))
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", nargs="?")
    parser.add_argument("scans", nargs="*", help="RECORDING:SCAN, or RECORDING for every scan")
    parser.add_argument("--leave-one-out", default=None, metavar="CONFIG",
                        help="YAML listing per recording a checkpoint that never saw it")
    parser.add_argument("--panels", default=None, help="folder for side-by-side PNGs")
    args = parser.parse_args(argv)
    if bool(args.leave_one_out) == bool(args.checkpoint):
        parser.error("give either CKPT and RECORDING:SCAN items or --leave-one-out CONFIG")
    if args.checkpoint and not args.scans:
        parser.error("expected at least one RECORDING:SCAN after the checkpoint")
    try:
        if args.leave_one_out:
            results = leave_one_out(args.leave_one_out, args.panels)
        else:
            print(HEAD)
            model = load_model(args.checkpoint)
            items = [(*parse_item(item), None) for item in args.scans]
            results = [("all", score_items(model, items, args.panels))]
    except LidarEnhError as exc:
        print(f"colorize_holdout: error: {exc}", file=sys.stderr)
        return 2
    if not any(rows for _, rows in results):
        print("colorize_holdout: error: no scan left to score (every one lacks a channel the "
              "colour spec needs)", file=sys.stderr)
        return 2
    for name, rows in results:
        if rows:
            print(summary_line(name, rows))
    return 0


def summary_line(name: str, rows: list[dict]) -> str:
    """Pooled ratio and coherence of one recording's scans.

    Coherence = 1 - roughness / roughness of the same colours shuffled: 1 for flat colour
    regions, 0 for per-pixel noise; reported for the prediction and as a share of the target's.
    """
    ratio = sum(r["l1"] for r in rows) / sum(r["mean"] for r in rows)
    pred = sum(1.0 - r["coher"] for r in rows) / len(rows)
    target = sum(1.0 - r["c_tgt"] for r in rows) / len(rows)
    return (f"{name}: {len(rows)} scan(s), l1 / mean-baseline = {ratio:.3f}, coherence "
            f"{pred:.3f} = {pred / target:.2f} x the target's {target:.3f}")


if __name__ == "__main__":
    sys.exit(main())
