"""`lidarenh sample --models DIR... --combo comb_3 INPUT --out OUT`: keypoint-sampled clouds.

Runs the paper's Algorithm 1 (enhance -> keypoints -> MNN tracking -> point indices) with
exported models (``lidarenh export`` folders, onnxruntime or TorchScript; no Lightning) over
every scan of INPUT and writes the kept points with all their fields as an unorganized cloud:
a ROS1 bag when OUT ends in ``.bag``, else a ROS2 bag folder, plus the ground truth and the
keypoints on ``/lidarenh/keypoints``; or ``--format npz``: one .npz per scan. Formats:
:mod:`lidarenh.io.sampled`. Put ``--models`` after INPUT or before another option (it takes
one or more folders).
"""

from __future__ import annotations

import argparse
import sys

from lidarenh.io.sources import open_recording
from lidarenh.sampling.runner import write_samples
from lidarenh.sampling.units import models_mismatch


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", help="a recording open_recording reads (bag, pcap, osf, folder)")
    parser.add_argument("--models", nargs="+", default=[], metavar="DIR",
                        help="exported model folders (SR per channel, at most one colorizer)")
    parser.add_argument("--combo", default="comb_3",
                        help="image combination (default comb_3; names in --combos)")
    parser.add_argument("--combos", default=None,
                        help="YAML of combinations (default: the paper's comb_0..comb_6)")
    parser.add_argument("--out", required=True, help="output .bag, bag folder or .npz folder")
    parser.add_argument("--format", default="bag", choices=("bag", "npz"),
                        help="bag (default) or npz (one file per scan)")
    parser.add_argument("--detector", default="orb", help="keypoint detector (default orb)")
    parser.add_argument("--max-keypoints", type=int, default=500,
                        help="keypoints per image plane (default 500)")
    parser.add_argument("--weights", default=None, help="ALIKED weights file (detector aliked)")
    parser.add_argument("--detection-threshold", type=float, default=None,
                        help="ALIKED score threshold (default 0.2)")
    parser.add_argument("--min-similarity", type=float, default=None,
                        help="track float descriptors by cosine MNN above this (paper's ALIKED: "
                             "0.8); binary ones (ORB) stay Hamming")
    parser.add_argument("--pyramid-levels", type=int, default=None,
                        help="ORB scale levels (default OpenCV's 8; fewer cost less, see "
                             "docs/reports/2026-12-24-sensor-rate.md)")
    parser.add_argument("--signal-channel", default="signal",
                        help="frame channel used as the signal image (default signal)")
    parser.add_argument("--scans", type=int, default=None, help="only the first N scans")
    parser.add_argument("--topic", default=None, help="point-cloud topic of a bag")
    parser.add_argument("--metadata", default=None, help="sensor metadata JSON")
    parser.add_argument("--ground-truth", default=None, help="side file of poses (TUM, KITTI)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out")


def run(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    # deferred: OpenCV and the model runtimes load when sampling, not for --help
    from lidarenh.sampling.sampler import Sampler

    sampler = Sampler.from_exported(
        *args.models, combo=args.combo, combos=args.combos, detector=args.detector,
        max_keypoints=args.max_keypoints, weights=args.weights,
        signal_channel=args.signal_channel, detection_threshold=args.detection_threshold,
        min_similarity=args.min_similarity, pyramid_levels=args.pyramid_levels,
    )
    recording = open_recording(args.input, topic=args.topic, metadata=args.metadata,
                               ground_truth=args.ground_truth)
    total = len(recording) if args.scans is None else min(args.scans, len(recording))
    if len(recording):  # a channel far outside a model's training values: said before running
        for text in models_mismatch(sampler.enhancer.super_resolvers.values(), recording[0],
                                    str(args.input), sampler.enhancer.signal_channel):
            print(f"warning: {text}", file=sys.stderr)
    columns = ("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
               TimeRemainingColumn())
    with Progress(*columns, transient=True) as bar:
        task = bar.add_task(f"sampling {sampler.combo.name}", total=total)
        summary = write_samples(recording, sampler, args.out, fmt=args.format, scans=total,
                                overwrite=args.overwrite,
                                progress=lambda done, _: bar.update(task, completed=done))
    print(f"wrote {summary['out']} ({summary['scans']} scans, {args.format}): "
          f"{summary['points_per_scan']:.0f} points per scan, "
          f"{summary['percent_of_raw']:.2f} % of the {summary['raw_points_per_scan']:.0f} returns")
    if recording.ground_truth is None:
        print("the input has no ground truth, so none was written")
    return 0
