"""KISS-ICP over each method's clouds, and the ``raw`` / ``voxel`` baselines' clouds.

A method's clouds are registered with KISS-ICP's input voxelization off (the paper's
sampled-points mode); ``raw`` is KISS-ICP as shipped (its own voxelization on), ``voxel`` keeps
one point per voxel of KISS-ICP's voxel size and is registered like a sample. Point times go
to KISS-ICP as fractions of the scan in [0, 1], or None when the source measured none.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from lidarenh.io.clouds.to_frame import TIME_FIELDS
from lidarenh.io.frame import LidarFrame
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.odometry.progress import progress
from lidarenh.odometry.settings import OdometrySettings
from lidarenh.sampling.sampler import points_of


@dataclass
class MethodRun:
    """What one method produced on one recording."""

    method: str  # combination name, "raw", "voxel", a prior-work name or a sampler name
    group: str  # "combo" / "baseline" / "prior" / "equal_budget" / "sweep"
    model: str
    budget: str = ""  # "" (its own count), "match:<method>" (equal budget) or a sweep entry
    clouds: list = field(default_factory=list)  # [(xyz (N, 3) m, t (N,) or None)] per frame
    points: list = field(default_factory=list)  # points per frame
    counts: dict = field(default_factory=lambda: defaultdict(int))  # image kind -> points
    seconds: float = 0.0  # sampling time (preprocess .. match) summed over frames
    read_seconds: float = 0.0  # decoding the recording (baselines only; not reported)


@dataclass
class Registered:
    """One method's KISS-ICP trajectory: poses (N, 4, 4), first scan at the origin."""

    run: MethodRun
    poses: np.ndarray
    seconds_per_frame: float  # registration alone, without reading or sampling


def has_point_times(frame: LidarFrame) -> bool:
    """False when the frame's column times are nominal, not measured: a source cloud without a
    time field (e.g. PCD folders). Deskewing with nominal times would smear keyframes taken
    0.5 s apart (nuScenes) by the whole inter-frame motion, so such frames are not deskewed."""
    names = frame.points.dtype.names if frame.points is not None else None
    return names is None or any(n in names for n in TIME_FIELDS)


def kiss_times(frame: LidarFrame, t: np.ndarray) -> np.ndarray | None:
    """Per-point times (N,) in [0, 1] for KISS-ICP's deskewing, or None (no deskewing) when the
    frame's times are nominal or all equal."""
    if not has_point_times(frame):
        return None
    return None if len(t) == 0 or np.ptp(t) == 0 else t


def voxel_sample(xyz: np.ndarray, voxel: float) -> np.ndarray:
    """Indices of one point per occupied voxel (the first in input order), sorted."""
    keys = np.floor(xyz / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


def pixel_points(frame: LidarFrame) -> tuple[np.ndarray, np.ndarray]:
    """(xyz (N, 3), t (N,)) of every cloud point that has a pixel (either layer of an
    unorganized cloud's image), in cloud order."""
    return points_of(frame, frame.on_pixels())


def baseline_cloud(frame: LidarFrame, odometry: OdometrySettings, which: str):
    """(xyz, t) of baseline ``raw`` (every point with a pixel) or ``voxel`` for one frame."""
    xyz, t = pixel_points(frame)
    if which == "voxel":
        keep = voxel_sample(xyz, odometry.voxel)
        xyz, t = xyz[keep], t[keep]
    return xyz, kiss_times(frame, t)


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


def register_runs(runs: Iterable[MethodRun], odometry: OdometrySettings) -> list[Registered]:
    """KISS-ICP (voxelization off) over each method's sampled clouds, freed once registered."""
    results = []
    for run in runs:
        poses, sec = register(run.clouds, odometry, downsample=False)
        results.append(Registered(run, poses, sec))
        run.clouds = []
    return results


def register_baselines(
    recording, baselines: list[str], odometry: OdometrySettings, position: int = 0
) -> list[Registered]:
    """KISS-ICP over each baseline's clouds, made frame by frame from `recording` (an
    OdometryRecording) while registering; each is charged for making its clouds, not reading."""
    results = []
    for which in baselines:
        run = MethodRun(which, "baseline", "baselines")
        clouds = _baseline_clouds(recording, odometry, run, position)
        poses, sec = register(clouds, odometry, downsample=(which == "raw"))
        # registration timed the whole loop: take out reading and cloud making
        overhead = (run.seconds + run.read_seconds) / max(len(poses), 1)
        results.append(Registered(run, poses, sec - overhead))
    return results


def _baseline_clouds(
    recording, odometry: OdometrySettings, run: MethodRun, position: int
) -> Iterator[tuple]:
    """Yield the (xyz, t) of baseline `run.method` per scan; times its making and reading."""
    which, n = run.method, recording.scans
    read = 0.0  # decoding the recording is not the baseline's cost
    for i in progress(range(n), n, f"{recording.label} {which}", position):
        t = time.perf_counter()
        frame = recording.frame(i)
        t1 = time.perf_counter()
        cloud = baseline_cloud(frame, odometry, which)
        run.seconds += time.perf_counter() - t1
        read += t1 - t
        run.points.append(len(cloud[0]))
        yield cloud
    run.read_seconds = read
