"""3 px keypoint repeatability of every detector on every image kind, per recording.

    python eval/repeatability.py --recordings '[{path: /tmp/hall, max_scans: 30}]' \
        --detectors '[orb, sift, gftt, fast, dog, harris, aliked]' \
        --weights ../shared/weights/aliked-n16.pth --out results/repeatability

Writes out/repeatability_detectors.md|csv (rows detector/image kind, columns recordings) and
out/config.yaml, the folder built beside its name and swapped in when complete. Options are
the arguments of `evaluate_repeatability`.
"""

from __future__ import annotations

import os
import sys
from dataclasses import asdict
from pathlib import Path

from lidarenh.errors import LidarEnhError, exit_status
from lidarenh.io.atomic import AtomicOutput, check_replaceable
from lidarenh.io.sources import open_recording
from lidarenh.odometry.pipeline import ModelSpec, RecordingSpec, SamplingSettings, build_enhancer
from lidarenh.odometry.repeatability import sequence_repeatability
from lidarenh.odometry.report import write_grid
from lidarenh.sampling.combos import IMAGE_KINDS
from lidarenh.sampling.keypoints import make_detector


def evaluate_repeatability(
    recordings: list[RecordingSpec],
    out: str = "results/repeatability",
    detectors: list[str] = ("orb", "sift", "gftt", "fast", "dog", "harris"),
    models: list[ModelSpec] | None = None,
    max_keypoints: int = 500,
    weights: str | None = None,
    threshold_px: float = 3.0,
    signal_channel: str = "signal",
) -> dict:
    """Repeatability table for recordings (RecordingSpec) x detectors x image kinds.

    Args:
        recordings: recordings with ground truth.
        detectors: names from lidarenh.sampling.keypoints.DETECTORS.
        models: ModelSpec sets for the enhanced kinds (default none: rng and sig only).
        weights: ALIKED weights file (needed for "aliked").
    """
    import torch

    torch.set_num_threads(1)
    check_replaceable(Path(out), "config.yaml", "repeatability results folder")  # before work
    specs = list(recordings)
    model_specs = list(models) if models else [ModelSpec()]
    sampling = SamplingSettings(signal_channel=signal_channel)
    enhancers = [(m.name, build_enhancer(m, sampling)) for m in model_specs]
    config = {
        "recordings": [asdict(s) for s in specs],
        "detectors": list(detectors),
        "models": [asdict(m) for m in model_specs],
        "max_keypoints": max_keypoints,
        "weights": weights,
        "threshold_px": threshold_px,
        "signal_channel": signal_channel,
    }
    table: dict[str, dict[str, float]] = {}
    for spec in specs:
        rec = open_recording(
            spec.path,
            ground_truth=spec.ground_truth,
            gt_tolerance_s=spec.gt_tolerance_s,
            **spec.options,
        )
        if rec.ground_truth is None:
            raise LidarEnhError(f"{spec.path}: expected ground truth for repeatability, found none")
        n = len(rec) if spec.max_scans is None else min(len(rec), spec.max_scans)
        frames = [rec[i] for i in range(n)]
        poses = rec.ground_truth.at([f.stamp_ns for f in frames], tolerance_s=spec.gt_tolerance_s)
        for model, enhancer in enhancers:
            kinds = sorted(enhancer.available(frames[0]), key=list(IMAGE_KINDS).index)
            for name in detectors:
                detector = make_detector(name, max_keypoints=max_keypoints, weights=weights)
                scores = sequence_repeatability(
                    frames, poses, lambda f, e=enhancer, k=kinds: e(f, k), detector, threshold_px
                )
                for kind, value in scores.items():
                    table.setdefault(f"{name}/{model}/{kind}", {})[spec.label] = value
                print(
                    f"{spec.label} {model} {name}: "
                    + ", ".join(f"{k} {v:.3f}" for k, v in scores.items()),
                    flush=True,
                )
    print(write_results(Path(out), config, table, [s.label for s in specs]))
    return table


def write_results(out: Path, config: dict, table: dict, labels: list[str]) -> str:
    """out/config.yaml and out/repeatability_detectors.md|csv (rows detector/model/image kind,
    columns recording `labels`), the folder built beside `out` and swapped in when complete
    (a killed run leaves the previous results); returns the Markdown table."""
    import numpy as np
    import yaml

    grid = [(key, [row.get(label, float("nan")) for label in labels]) for key, row in table.items()]
    with AtomicOutput(out, overwrite=True, what="repeatability results") as staged:
        staged.mkdir()
        (staged / "config.yaml").write_text(yaml.safe_dump(config))
        return write_grid(
            staged, "repeatability_detectors",
            f"{config['threshold_px']:g} px repeatability (detector/model/image kind)",
            "detector/model/image", labels, grid,
            md_cell=lambda v: "-" if np.isnan(v) else f"{v:.3f}",
            csv_cell=lambda v: v,
        )


def cli_main(args: list[str] | None = None) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    from jsonargparse import CLI

    return exit_status(
        "eval/repeatability.py", CLI, evaluate_repeatability, args=args, as_positional=False
    )


if __name__ == "__main__":
    sys.exit(cli_main())
