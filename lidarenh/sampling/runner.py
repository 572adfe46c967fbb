"""Run a :class:`~lidarenh.sampling.sampler.Sampler` over a recording and write what it kept.

The points of every scan go out as a bag or as one .npz per scan (formats in
:mod:`lidarenh.io.sampled`), so KISS-ICP, ROS tools or any other odometry can consume them;
:func:`lidarenh.io.sampled.read_sampled` reads them back as KISS-ICP input.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.atomic import AtomicOutput
from lidarenh.io.sampled import (
    DEFAULT_CLOUD_TOPIC,
    SampledBagWriter,
    keypoint_table,
    sampled_points,
    truth_topic,
    write_npz_scan,
)
from lidarenh.io.trajectory import write_tum

FORMATS = ("bag", "npz")


def sampler_info(sampler, source: str) -> dict:
    """What produced a sampled output (written beside it): combination, detector, models."""
    enh = sampler.enhancer
    models = list(enh.super_resolvers.values()) + ([enh.colorizer] if enh.colorizer else [])
    described = []
    for model in models:
        info = model.info or {}
        described.append({"path": str(model.path), "kind": info.get("kind"),
                          "backend": info.get("backend", "checkpoint"),
                          "sha256": info.get("sha256"), "channel": info.get("channel")})
    return {"combo": sampler.combo.name, "kinds": list(sampler.combo.images),
            "detector": getattr(sampler.detector, "name", type(sampler.detector).__name__),
            "max_distance": sampler.max_distance, "signal_channel": enh.signal_channel,
            "min_similarity": getattr(sampler, "min_similarity", None),
            "models": described, "source": source,
            "keypoint_fields": "u v: native pixel column/row; kind: index into kinds; "
                               "index: row of the keypoint's point in the sampled cloud"}


def write_samples(
    recording,
    sampler,
    out: str | Path,
    *,
    fmt: str = "bag",
    scans: int | None = None,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Sample every scan (the first `scans`) of `recording` and write the kept points.

    Args:
        recording: a Recording (open_recording).
        sampler: a Sampler (its stream is reset first).
        out: a ``.bag`` file (ROS1) or folder (ROS2 bag; with ``fmt="npz"``, the .npz folder).
        fmt: "bag" or "npz".
        progress: called with (scans done, total) after each scan.

    Returns:
        {"out", "scans", "points_per_scan", "raw_points_per_scan", "percent_of_raw"}.
    """
    if fmt not in FORMATS:
        raise ConfigError(f"unknown output format {fmt!r}: expected one of {', '.join(FORMATS)}")
    out = Path(out)
    total = len(recording) if scans is None else min(scans, len(recording))
    if total < 1:
        raise LidarEnhError(f"{recording.path}: expected at least one scan, found none")
    source = str(recording.path)
    info = sampler_info(sampler, source)
    info["frequency_hz"] = float(recording.geometry.frequency_hz)  # scan period for times
    truth = recording.ground_truth
    kept, raw = [], []
    sampler.reset()
    with AtomicOutput(out, overwrite) as staging:
        frames = (recording[i] for i in range(total))
        if fmt == "bag":
            topic = getattr(recording, "topic", None) or DEFAULT_CLOUD_TOPIC
            with SampledBagWriter(staging, cloud_topic=topic, gt_topic=truth_topic(recording),
                                  info=info) as bag:
                for i, frame in enumerate(frames):
                    indices, cloud, table = _sample(sampler, frame)
                    bag.write_scan(frame.stamp_ns, cloud, table)
                    kept.append(len(indices))
                    raw.append(int(frame.valid.sum()))
                    if progress:
                        progress(i + 1, total)
                if truth is not None:
                    bag.write_truth(truth.stamps_ns, truth.poses)
        else:
            import json

            staging.mkdir()
            for i, frame in enumerate(frames):
                indices, cloud, table = _sample(sampler, frame)
                pose = _pose_at(truth, frame.stamp_ns)
                write_npz_scan(staging, i, frame, indices, cloud, table, pose)
                kept.append(len(indices))
                raw.append(int(frame.valid.sum()))
                if progress:
                    progress(i + 1, total)
            (staging / "sampler.json").write_text(json.dumps(info, indent=2) + "\n")
            if truth is not None:
                write_tum(truth, staging / "ground_truth.tum")
    mean_kept, mean_raw = float(np.mean(kept)), float(np.mean(raw))
    return {"out": out, "scans": total, "points_per_scan": mean_kept,
            "raw_points_per_scan": mean_raw, "percent_of_raw": 100.0 * mean_kept / max(mean_raw, 1)}


def _sample(sampler, frame):
    indices = sampler(frame)
    cloud = sampled_points(frame, indices)
    table = keypoint_table(sampler.keypoints(frame), list(sampler.combo.images), indices)
    return indices, cloud, table


def _pose_at(truth, stamp_ns: int) -> np.ndarray | None:
    """Ground-truth pose at a scan stamp, None when there is none near it."""
    if truth is None:
        return None
    try:
        return truth.at([stamp_ns])[0]
    except LidarEnhError:
        return None
