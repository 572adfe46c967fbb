"""`lidarenh upsample --format pcd|npz|bag`: super-resolved range scans written as points.

The part of :mod:`lidarenh.cli.upsample` that turns each super-resolved range image into xyz
(lidarenh.sensor.upsampled) and writes it with lidarenh.io.upsampled:
``OUT/<stem>_range_<tag>_<format>/`` (a PCD folder, a folder of .npz files, or a ROS2 bag
folder) plus ``OUT/upsample.json``, inside the OUT folder that lidarenh.cli.upsample builds
beside its name and swaps in when complete.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.io.atomic import AtomicOutput
from lidarenh.io.upsampled import (
    UpsampledBagWriter,
    scan_points,
    write_npz_scan,
    write_pcd_scan,
    write_truth_tum,
)


def write_clouds(
    args: argparse.Namespace,
    recording,
    scans: Iterable[int],
    super_resolve: Callable[[object], np.ndarray],
    factors: tuple[int, int],
    info: dict,
    staged: Path,
) -> int:
    """Write the scans `scans` of `recording` in ``args.format``; returns the exit status 0.

    Args:
        args: the parsed command line (checkpoint, input, out, format).
        recording: the opened input.
        scans: scan numbers to write.
        super_resolve: frame -> (sy H, sx W) float32 range in metres, 0 = no return.
        factors: (row, column) upsampling factors of the model.
        info: the checkpoint's ``"lidarenh"`` dict (degradation, normalization).
        staged: where the ``args.out`` folder is being built (it is swapped onto
            ``args.out`` after this returns; the paths reported name ``args.out``).
    """
    sy, sx = factors
    tag = f"x{sy}" if sy == sx else f"x{sy}x{sx}"
    degradation = info.get("degradation", "area")
    out = Path(args.out)
    stem = Path(args.input).name.split(".")[0]
    final = Path(staged) / f"{stem}_range_{tag}_{args.format}"
    truth = getattr(recording, "ground_truth", None)
    scans = list(scans)
    with AtomicOutput(final, overwrite=True, what="upsampled clouds") as target:
        names = (stem, tag)
        points, native_points = _write_scans(args.format, target, recording, scans,
                                             super_resolve, factors, degradation, names)
    (Path(staged) / "upsample.json").write_text(json.dumps({
        "checkpoint": str(Path(args.checkpoint).resolve()),
        "input": str(Path(args.input).resolve()),
        "channel": "range",
        "factors": [sy, sx],
        "degradation": degradation,
        "format": args.format,
        "output": str(out / final.name),
        "scans": scans,
        "points": points,
        "native_points": native_points,
        "ground_truth_poses": 0 if truth is None else len(truth),
    }, indent=2))
    ratio = points / max(native_points, 1)
    print(f"wrote {len(scans)} {tag} range scan(s) as {args.format} to {out / final.name}: "
          f"{points} points, "
          f"{ratio:.2f}x the {native_points} of the input")
    return 0


def _write_scans(fmt: str, target: Path, recording, scans: list[int],
                 super_resolve: Callable[[object], np.ndarray], factors: tuple[int, int],
                 degradation: str, names: tuple[str, str]) -> tuple[int, int]:
    """Write every scan (and the ground truth) at `target`; returns (points, native points)."""
    from lidarenh.sensor.upsampled import upsampled_geometry

    stem, tag = names
    truth = getattr(recording, "ground_truth", None)
    points, native_points = 0, 0
    writer = None
    if fmt == "bag":
        first = recording[scans[0]]
        writer = UpsampledBagWriter(
            target, upsampled_geometry(first.geometry, factors, degradation)
        ).__enter__()
    else:
        target.mkdir(parents=True)
    try:
        for i in scans:
            frame = recording[i]
            geometry = upsampled_geometry(frame.geometry, factors, degradation)
            scan = scan_points(frame, super_resolve(frame), geometry, factors)
            points += int(scan["valid"].sum())
            native_points += int(frame.valid.sum())
            if fmt == "pcd":
                write_pcd_scan(target, frame, scan)
            elif fmt == "npz":
                pose = _pose_at(truth, frame.stamp_ns, recording)
                write_npz_scan(target / f"{stem}_{frame.index:05d}_range_{tag}.npz",
                               frame, scan, geometry, pose)
            else:
                writer.write_frame(frame, scan)
        if writer is not None:
            writer.write_truth(truth)
        elif fmt == "pcd":
            write_truth_tum(target, truth)
    finally:
        if writer is not None:
            writer.__exit__(None, None, None)
    return points, native_points


def _pose_at(truth, stamp_ns: int, recording) -> np.ndarray | None:
    """The ground-truth pose at a scan stamp (interpolated), or None without one in reach."""
    if truth is None or not len(truth):
        return None
    try:
        return truth.at([stamp_ns], getattr(recording, "gt_tolerance_s", 0.05))[0]
    except LidarEnhError:
        return None
