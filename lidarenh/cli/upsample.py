"""`lidarenh upsample CKPT INPUT --out DIR`: super-resolve the scans of a recording.

For every scan (or only ``--scan N``) the checkpoint's channel is normalised as in training,
upsampled over the full 360 degrees (wrap-around in azimuth, column tiles with circular
context, seam-free), de-normalised and written as

- ``<stem>_<scan>_<channel>_x<s>.npy``: float32 (sH, sW) in sensor units (metres for range),
  0 where the native pixel under it had no return (``x<s>x1`` and (sH, W) for a model trained
  on dropped beams);
- ``<stem>_<scan>_<channel>_x<s>.png``: 16-bit PNG; range in 4 mm units (as the Ouster driver's
  range image; 0 = no return), other channels in sensor units clipped to 0..65535;

plus ``upsample.json`` saying which checkpoint, channel, scale and units produced them.
The ``--out`` folder is built beside its name and swapped in when complete, replacing an
earlier upsample output there (a folder of other files is refused); a killed run leaves the
previous output as it was.

``--format pcd|npz|bag`` (range models) writes the super-resolved range as xyz points instead:
new rows at interpolated beam elevations, new columns at interpolated azimuths, the sensor's
beam-origin offset honoured (lidarenh.sensor.upsampled); a PCD folder or a ROS2 bag that
``open_recording`` reads back (the bag and the PCD folder keep the input's ground truth), or
organized .npz arrays; see lidarenh.io.upsampled. Each output appears complete or not at all.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from lidarenh.cli.upsample_clouds import write_clouds
from lidarenh.data.store import channel_valid
from lidarenh.errors import ConfigError, fail
from lidarenh.io.atomic import AtomicOutput, check_replaceable
from lidarenh.io.sources import open_recording
from lidarenh.sampling.units import unit_mismatch

RANGE_PNG_UNIT_M = 0.004  # metres per PNG count for range, like the Ouster range image
MANIFEST = "upsample.json"  # marks a folder as an upsample output, which a rerun may replace


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", help="a super-resolution checkpoint (.ckpt) of train/sr.py")
    parser.add_argument("input", help="a recording open_recording reads (bag, pcap, osf, folder)")
    parser.add_argument("--out", required=True,
                        help="output folder (created; replaced whole when it holds an earlier "
                             "upsample.json)")
    parser.add_argument("--scan", type=int, default=None, help="only this scan (0-based)")
    parser.add_argument("--scale", type=int, default=None,
                        help="upsampling factor; must be one the checkpoint was trained for")
    parser.add_argument("--tile-columns", type=int, default=256,
                        help="LR columns per tile (bounds memory); 0 = whole scan at once")
    parser.add_argument("--margin", type=int, default=None,
                        help="circular context columns per tile side (default 24)")
    parser.add_argument("--topic", default=None, help="point-cloud topic of a bag")
    parser.add_argument("--metadata", default=None, help="sensor metadata JSON")
    parser.add_argument("--format", default="npy", choices=("npy", "pcd", "npz", "bag"),
                        help="npy: .npy + 16-bit .png images (default); pcd/npz/bag: range "
                             "models only, xyz points of the super-resolved scan")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    # deferred: torch loads when a checkpoint runs, not for --help
    import torch

    from lidarenh.checkpoint import load_checkpoint
    from lidarenh.nets.tiled import DEFAULT_MARGIN, upsample_wrapped
    from lidarenh.preprocess.normalize import ChannelNorm

    check_tiling(args)  # before anything is read or written
    net, info, _ = load_checkpoint(args.checkpoint, expected_kind="sr", scale=args.scale)
    scale = args.scale or int(info["scale"])
    channel = info["channel"]
    if args.format != "npy" and channel != "range":
        raise ConfigError(f"{args.checkpoint}: --format {args.format} needs a range model, "
                          f"found a {channel} model")
    norm = ChannelNorm.from_dict(info["normalization"])
    recording = open_recording(args.input, topic=args.topic, metadata=args.metadata)
    scans = range(len(recording)) if args.scan is None else [args.scan]
    if args.scan is not None and not 0 <= args.scan < len(recording):
        raise ConfigError(
            f"{args.input}: expected a scan number in 0..{len(recording) - 1}, found {args.scan}"
        )
    out = Path(args.out)
    check_replaceable(out, MANIFEST, "upsample output")  # before any work
    first = recording[scans[0]]  # a channel far outside the training values: said first
    mismatch = unit_mismatch(info, first.channel(channel), channel_valid(first, channel),
                             recording=str(args.input), model=str(args.checkpoint))
    if mismatch:
        print(f"warning: {mismatch}", file=sys.stderr)
    stem = Path(args.input).name.split(".")[0]
    margin = DEFAULT_MARGIN if args.margin is None else args.margin
    multi = len(getattr(net, "scales", (scale,))) > 1  # a multi-scale net is told the factor
    # (row, column) factors: (s, s), or (s, 1) for a model trained on dropped beams
    sy, sx = (scale, scale) if multi else tuple(getattr(net, "factors", (scale, scale)))
    tag = f"x{sy}" if sy == sx else f"x{sy}x{sx}"

    def apply(x: torch.Tensor) -> torch.Tensor:
        return net(x, scale) if multi else net(x)

    def super_resolve(frame) -> np.ndarray:
        """(sy H, sx W) float32 sensor units, 0 where the native pixel had no return."""
        image = torch.from_numpy(np.ascontiguousarray(frame.channel(channel), np.float32))
        valid = torch.from_numpy(channel_valid(frame, channel))
        x = norm(image, valid)[None, None]  # (1, 1, H, W) normalised, 0 where invalid
        with torch.inference_mode():
            y = upsample_wrapped(apply, x, (sy, sx), tile_columns=args.tile_columns or None,
                                 margin=margin)
        keep = valid.repeat_interleave(sy, 0).repeat_interleave(sx, 1)  # (sy H, sx W)
        return (norm.inverse(y[0, 0]).clamp_min(0) * keep).numpy().astype(np.float32)

    # the whole --out folder is built beside it and swapped in when complete: a killed run
    # leaves the previous output as it was (lidarenh.io.atomic)
    with AtomicOutput(out, overwrite=True, what="upsample output") as staged:
        staged.mkdir()
        if args.format != "npy":
            return write_clouds(args, recording, scans, super_resolve, (sy, sx), info, staged)
        written = []
        for i in scans:
            frame = recording[i]
            sr = super_resolve(frame)
            name = f"{stem}_{frame.index:05d}_{channel}_{tag}"
            np.save(staged / f"{name}.npy", sr)
            write_png16(staged / f"{name}.png", sr, channel)
            written.append(name)
        write_manifest(staged / MANIFEST, args, info, scale, (sy, sx), written)
    print(f"wrote {len(written)} {tag} {channel} image(s) to {out}")
    return 0


def write_manifest(path: Path, args: argparse.Namespace, info: dict, scale: int,
                   factors: tuple[int, int], written: list[str]) -> None:
    """upsample.json of an image output: checkpoint, channel, scale, units, scan names."""
    channel = info["channel"]
    path.write_text(json.dumps({
        "checkpoint": str(Path(args.checkpoint).resolve()),
        "input": str(Path(args.input).resolve()),
        "channel": channel,
        "scale": scale,
        "factors": list(factors),
        "normalization": info["normalization"],
        "npy_units": "metres" if channel == "range" else "sensor units",
        "png_units": f"{RANGE_PNG_UNIT_M} m" if channel == "range" else "sensor units",
        "scans": written,
    }, indent=2))


def check_tiling(args: argparse.Namespace) -> None:
    """--tile-columns >= 0 (0 = whole scan) and --margin >= 0, or a ConfigError naming them."""
    if args.tile_columns is not None and args.tile_columns < 0:
        raise ConfigError(f"--tile-columns: expected 0 (whole scan) or a positive number of "
                          f"columns, found {args.tile_columns}")
    if args.margin is not None and args.margin < 0:
        raise ConfigError(f"--margin: expected 0 or more context columns, found {args.margin}")


def write_png16(path: Path, image, channel: str) -> None:
    """(H, W) float32 sensor units -> 16-bit PNG (range in 4 mm counts)."""
    import cv2
    import numpy as np

    counts = image / RANGE_PNG_UNIT_M if channel == "range" else image
    data = np.clip(np.rint(counts), 0, 65535).astype(np.uint16)
    if not cv2.imwrite(str(path), data):
        raise fail(path, "a writable PNG path", "a write error")
