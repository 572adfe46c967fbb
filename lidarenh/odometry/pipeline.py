"""The downstream score of one recording: Algorithm 1 for every combination, plus the baselines.

For each model set (SR / colorization checkpoints, or none), every frame is preprocessed and
enhanced, keypoints are detected and MNN-tracked per image kind, and each combination's tracked
points go to KISS-ICP with its voxelization off (lidarenh.odometry.kiss). The baselines run in
the same call: ``raw`` (all valid points, KISS-ICP as shipped, i.e. with its own voxelization),
``voxel`` (the sampler is a voxel grid of KISS-ICP's voxel size, one point per voxel, then
registered like the keypoint samples, without further voxelization) and the prior work's k_j
neighbourhoods (first model set only; they use native rng/sig keypoints).
Trajectories are scored with evo against the recording's ground truth when it has one.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.io.frame import LidarFrame
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.odometry.metrics import trajectory_errors
from lidarenh.odometry.repeatability import repeatability, to_native
from lidarenh.odometry.settings import (  # noqa: F401 - re-exported for callers
    ModelSpec,
    OdometrySettings,
    RecordingSpec,
    SamplingSettings,
    build_enhancer,
)
from lidarenh.sampling.combos import Combination
from lidarenh.sampling.enhance import Enhancer
from lidarenh.sampling.keypoints import make_detector
from lidarenh.sampling.neighbourhood import PriorWork
from lidarenh.sampling.sampler import KeypointSampler, points_of


def _timestamps_or_none(t: np.ndarray) -> np.ndarray | None:
    """KISS-ICP deskews with per-point times in [0, 1]; a cloud without timing gets None."""
    return None if len(t) == 0 or np.ptp(t) == 0 else t


def has_point_times(frame: LidarFrame) -> bool:
    """False when the frame's column times are nominal, not measured: a source cloud without a
    time field (e.g. PCD folders). Deskewing with nominal times would smear keyframes taken
    0.5 s apart (nuScenes) by the whole inter-frame motion, so such frames are not deskewed."""
    from lidarenh.io.clouds.to_frame import TIME_FIELDS

    names = frame.points.dtype.names if frame.points is not None else None
    return names is None or any(n in names for n in TIME_FIELDS)


def _times(frame: LidarFrame, t: np.ndarray) -> np.ndarray | None:
    return _timestamps_or_none(t) if has_point_times(frame) else None


def voxel_sample(xyz: np.ndarray, voxel: float) -> np.ndarray:
    """Indices of one point per occupied voxel (the first in input order), sorted."""
    keys = np.floor(xyz / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


@dataclass
class MethodRun:
    """What one method produced on one recording."""

    method: str  # combination name, "raw", "voxel" or a prior-work name
    group: str  # "combo" / "baseline" / "prior"
    model: str
    clouds: list = field(default_factory=list)  # [(xyz (N, 3), t (N,) or None)] per frame
    points: list = field(default_factory=list)  # points per frame
    counts: dict = field(default_factory=lambda: defaultdict(int))  # image kind -> points
    seconds: float = 0.0  # sampling time (preprocess .. match) summed over frames
    read_seconds: float = 0.0  # decoding the recording (baselines only; not reported)


def _progress(iterable, total: int, desc: str, position: int):
    from tqdm.auto import tqdm

    return tqdm(
        iterable, total=total, desc=desc, position=position, leave=False, dynamic_ncols=True
    )


def sample_recording(
    frames,
    models: list[tuple[str, Enhancer]],
    combos: list[Combination],
    prior_work: list[PriorWork],
    sampling: SamplingSettings,
    gt_at=None,
    desc: str = "",
    position: int = 0,
    total: int | None = None,
):
    """Run the samplers of every model set over `frames` (an iterable of LidarFrame).

    `gt_at(stamp_ns) -> (4, 4)` gives the ground-truth pose for repeatability (None: skip it).

    Returns:
        (runs: dict (model, method) -> MethodRun, repeatability: dict (model, kind) -> list of
        per-pair scores, stamps_ns list, raw_points list, stage seconds dict).
    """
    detector = make_detector(
        sampling.detector, max_keypoints=sampling.max_keypoints, weights=sampling.weights
    )
    samplers = [
        KeypointSampler(
            detector,
            # later model sets only add combos that use their models; native ones run once
            combos if i == 0 else [c for c in combos if c.needs_sr or c.needs_colour],
            prior_work if i == 0 else [],
            sampling.max_distance,
        )
        for i in range(len(models))
    ]
    runs: dict[tuple[str, str], MethodRun] = {}
    rep: dict[tuple[str, str], list] = defaultdict(list)
    stages: dict[str, float] = defaultdict(float)
    stamps, raw_points = [], []
    prev: dict[str, tuple[LidarFrame, dict]] = {}
    pose_before = None
    for frame in _progress(frames, total, desc, position):
        stamps.append(frame.stamp_ns)
        pose = gt_at(frame.stamp_ns) if gt_at is not None else None
        raw_points.append(int(frame.valid.sum()))
        for (name, enhancer), sampler in zip(models, samplers, strict=True):
            t0 = time.perf_counter()
            images = enhancer(frame, sampler.kinds())
            t1 = time.perf_counter()
            samples = sampler(images, frame)
            t2 = time.perf_counter()
            stages["enhance"] += t1 - t0
            stages["detect_match"] += t2 - t1
            for method, sample in samples.items():
                group = "prior" if method in {p.name for p in prior_work} else "combo"
                run = runs.setdefault((name, method), MethodRun(method, group, name))
                xyz, t = points_of(frame, sample.indices)
                run.clouds.append((xyz, _times(frame, t)))
                run.points.append(len(sample.indices))
                # making this method's images (not the other methods') + detect/match of them
                run.seconds += enhancer.cost(sample.counts) + sum(
                    sampler.seconds.get(k, 0.0) for k in sample.counts
                )
                for kind, n in sample.counts.items():
                    run.counts[kind] += n
            if pose is not None and name in prev:
                before, feats_before = prev[name]
                a_to_b = np.linalg.inv(pose_before) @ pose
                for kind, feats in sampler.features.items():
                    if kind in feats_before:
                        fb = feats_before[kind]
                        kp_a = to_native(fb["keypoints"], fb["image_shape"], before.shape)
                        kp_b = to_native(feats["keypoints"], feats["image_shape"], frame.shape)
                        rep[(name, kind)].append(
                            repeatability(kp_a, kp_b, before, frame, a_to_b).score
                        )
            prev[name] = (frame, dict(sampler.features))
        pose_before = pose
    return runs, rep, stamps, raw_points, dict(stages)


def baseline_cloud(frame: LidarFrame, odometry: OdometrySettings, which: str):
    """(xyz, t) of baseline ``raw`` (every point with a pixel) or ``voxel`` for one frame."""
    idx = np.unique(frame.point_index[frame.point_index >= 0])
    xyz, t = points_of(frame, idx)
    if which == "voxel":
        keep = voxel_sample(xyz, odometry.voxel)
        xyz, t = xyz[keep], t[keep]
    return xyz, _times(frame, t)


def register(clouds, odometry: OdometrySettings, downsample: bool) -> tuple[np.ndarray, float]:
    """KISS-ICP over [(xyz, t)]; returns poses (N, 4, 4) and seconds per frame."""
    t0 = time.perf_counter()
    poses = run_kiss_icp(
        clouds,
        max_range=odometry.max_range,
        min_range=odometry.min_range,
        voxel_size=odometry.voxel,
        downsample=downsample,
        deskew=odometry.deskew,
        threads=odometry.threads,
    )
    n = max(len(poses), 1)
    return np.asarray(poses), (time.perf_counter() - t0) / n


def ground_truth_poses(recording, spec: RecordingSpec, stamps_ns: list[int]) -> np.ndarray | None:
    """Ground-truth poses at the scan stamps, or None when the recording has none.

    Raises LidarEnhError (one sentence) when the ground truth does not cover the scans.
    """
    gt = recording.ground_truth
    if gt is None:
        return None
    stamps = np.asarray(stamps_ns, np.int64)
    overlap = (stamps >= gt.stamps_ns[0] - spec.gt_tolerance_s * 1e9) & (
        stamps <= gt.stamps_ns[-1] + spec.gt_tolerance_s * 1e9
    )
    if not overlap.any():
        raise LidarEnhError(
            f"{spec.ground_truth or spec.path}: expected ground truth overlapping the scans "
            f"({stamps[0] * 1e-9:.3f}-{stamps[-1] * 1e-9:.3f} s), found poses at "
            f"{gt.stamps_ns[0] * 1e-9:.3f}-{gt.stamps_ns[-1] * 1e-9:.3f} s"
        )
    return gt.at(stamps, tolerance_s=spec.gt_tolerance_s)


def _skip_notes(
    label: str,
    model: str,
    enhancer: Enhancer,
    frame: LidarFrame,
    combos: list[Combination],
    prior_work: list[PriorWork],
    first: bool,
) -> list[str]:
    """One sentence per combination (and prior work) that cannot run on this recording."""
    have = enhancer.available(frame)
    channels = {"range"} | ({"signal"} if "sig" in have else set())
    notes = []
    for combo in combos:
        if not set(combo.images) <= have:
            need_sr = {c for c in combo.channels if combo.needs_sr}
            why = combo.missing(
                channels, need_sr <= set(enhancer.super_resolvers), enhancer.colorizer is not None
            )
            notes.append(f"{label}: {combo.name} not run for model set {model!r} ({why})")
    if first and prior_work and not {"rng", "sig"} <= have:
        notes.append(
            f"{label}: prior work {', '.join(p.name for p in prior_work)} not run "
            f"(channel {enhancer.signal_channel} absent)"
        )
    return notes


def evaluate_recording(
    spec: RecordingSpec,
    enhancers: list[tuple[str, Enhancer]],
    combos: list[Combination],
    baselines: list[str],
    prior_work: list[PriorWork],
    sampling: SamplingSettings,
    odometry: OdometrySettings,
    out: Path | None,
    position: int = 0,
) -> dict:
    """Everything for one recording; writes its trajectories under ``out/<label>/`` (unless
    `out` is None). `enhancers`: (model-set name, Enhancer) pairs, see build_enhancer.

    Returns a plain dict: label, frames, notes, rows (one per model x method), repeatability,
    plot data (ground truth and aligned positions, per-frame APE), stage seconds.
    """
    import torch

    from lidarenh.io.sources import open_recording
    from lidarenh.io.trajectory import Trajectory, write_kitti, write_tum

    torch.set_num_threads(1)
    label = spec.label
    rec = open_recording(
        spec.path,
        ground_truth=spec.ground_truth,
        gt_tolerance_s=spec.gt_tolerance_s,
        **spec.options,
    )
    n = len(rec) if spec.max_scans is None else min(len(rec), spec.max_scans)
    if n < 2:
        raise LidarEnhError(f"{spec.path}: expected at least 2 scans for odometry, found {n}")
    first = rec[0]
    notes: list[str] = []
    if odometry.deskew and not has_point_times(first):
        notes.append(f"{label}: the clouds carry no per-point time, so scans are not deskewed")
    gt_at = None
    if rec.ground_truth is None:
        notes.append(f"{label}: no ground truth, so odometry is reported without errors")
    else:
        ground_truth_poses(rec, spec, [first.stamp_ns, rec[n - 1].stamp_ns])  # overlap check
        gt = rec.ground_truth
        gt_at = lambda stamp: gt.at([stamp], tolerance_s=spec.gt_tolerance_s)[0]  # noqa: E731
    if spec.signal_channel and spec.signal_channel != enhancers[0][1].signal_channel:
        enhancers = [(name, replace(enh, signal_channel=spec.signal_channel))
                     for name, enh in enhancers]
        notes.append(f"{label}: {spec.signal_channel} is the signal image (sig and its kinds)")
    for i, (name, enh) in enumerate(enhancers):
        notes += _skip_notes(label, name, enh, first, combos, prior_work, i == 0)
    frames = (rec[i] for i in range(n))
    runs, rep, stamps, raw_points, stages = sample_recording(
        frames, enhancers, combos, prior_work, sampling, gt_at, f"{label} sample", position, n
    )
    results: list[tuple[MethodRun, np.ndarray, float]] = []
    for run in runs.values():
        poses, sec = register(run.clouds, odometry, downsample=False)
        results.append((run, poses, sec))
        run.clouds = []
    for which in baselines:
        run = MethodRun(which, "baseline", "baselines")

        def clouds(which=which, run=run):
            read = 0.0  # decoding the recording is not the baseline's cost
            for i in _progress(range(n), n, f"{label} {which}", position):
                t = time.perf_counter()
                frame = rec[i]
                t1 = time.perf_counter()
                cloud = baseline_cloud(frame, odometry, which)
                run.seconds += time.perf_counter() - t1
                read += t1 - t
                run.points.append(len(cloud[0]))
                yield cloud
            run.read_seconds = read

        poses, sec = register(clouds(), odometry, downsample=(which == "raw"))
        overhead = (run.seconds + run.read_seconds) / max(len(poses), 1)
        results.append((run, poses, sec - overhead))
    gt_rel = None
    if gt_at is not None:
        gt_poses = rec.ground_truth.at(stamps, tolerance_s=spec.gt_tolerance_s)
        gt_rel = np.linalg.inv(gt_poses[0]) @ gt_poses
    rows, plot = (
        [],
        {
            "gt": None if gt_rel is None else gt_rel[:, :3, 3].tolist(),
            "methods": {},
            "errors": {},
            "stamps_s": [(s - stamps[0]) * 1e-9 for s in stamps],
        },
    )
    raw_mean = float(np.mean(raw_points))
    for run, poses, sec in results:
        if out is not None:
            folder = out / _safe(label) / _safe(run.model)
            folder.mkdir(parents=True, exist_ok=True)
            traj = Trajectory(
                np.asarray(stamps, np.int64), poses, frame=f"{run.model}/{run.method}"
            )
            write_tum(traj, folder / f"{run.method}.tum")
            write_kitti(traj, folder / f"{run.method}.kitti")
        row = {
            "recording": label,
            "model": run.model,
            "method": run.method,
            "group": run.group,
            "frames": len(poses),
            "points_per_frame": float(np.mean(run.points)),
            "raw_points_per_frame": raw_mean,
            "percent_of_raw": 100.0 * float(np.mean(run.points)) / max(raw_mean, 1.0),
            "ms_per_frame_sampling": 1e3 * run.seconds / max(len(poses), 1),
            "ms_per_frame_register": 1e3 * sec,
            "points_per_kind": {k: v / max(len(poses), 1) for k, v in run.counts.items()},
        }
        key = (
            run.method
            if run.group != "combo" or len(enhancers) == 1
            else f"{run.model}/{run.method}"
        )
        if gt_rel is not None:
            errors, aligned, per_frame = trajectory_errors(poses, gt_rel, plot["stamps_s"])
            row.update(errors.to_dict())
            plot["methods"][key] = aligned[:, :3, 3].tolist()
            plot["alignment"] = sorted(set(plot.get("alignment", [])) | {errors.alignment})
            plot["errors"][key] = per_frame.tolist()
        else:
            plot["methods"][key] = poses[:, :3, 3].tolist()
        rows.append(row)
    repeat = {f"{m}/{k}": float(np.nanmean(v)) for (m, k), v in rep.items() if len(v)}
    return {
        "recording": label,
        "path": spec.path,
        "frames": n,
        "notes": notes,
        "rows": rows,
        "repeatability": repeat,
        "plot": plot,
        "channels": first.channels_present(),
        "stage_seconds": stages,
    }


def _safe(name: str) -> str:
    """A file-name-safe version of a label."""
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "_"
