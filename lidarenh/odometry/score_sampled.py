"""KISS-ICP on what ``lidarenh sample`` wrote: the downstream score of a sampled bag.

Every point of every written cloud is registered with KISS-ICP's input voxelization off (the
paper's sampled-points mode, as :func:`lidarenh.odometry.pipeline.evaluate_recording` does for
a combination) and deskewed with the points' own time field; the trajectory is scored with evo
against the ground truth written with the clouds. On the same recording, models, combination
and settings this gives the numbers of the downstream score's row for that combination.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.io.sampled import read_sampled
from lidarenh.odometry.metrics import trajectory_errors
from lidarenh.odometry.registration import register
from lidarenh.odometry.settings import OdometrySettings


def _unit_times(t: np.ndarray | None, period_s: float) -> np.ndarray | None:
    """Point times in [0, 1] of the scan period, as the pipeline gives KISS-ICP; None when the
    cloud has no usable time (KISS-ICP then registers it without deskewing)."""
    if t is None or len(t) == 0:
        return None
    u = np.clip(t / period_s, 0.0, 1.0)
    return None if np.ptp(u) == 0 else u


def score_sampled(
    path: str | Path,
    odometry: OdometrySettings | None = None,
    *,
    gt_tolerance_s: float = 0.05,
) -> dict:
    """Register the sampled clouds of `path` (a bag or .npz folder from ``lidarenh sample``).

    Returns:
        {"frames", "points_per_frame", "poses" (N, 4, 4), "stamps_ns", and, when the output
        carries ground truth, the evo errors of :class:`~lidarenh.odometry.metrics.
        TrajectoryErrors` (ape_trans_mean, ape_trans_rmse, ape_rot_mean, ...)}.
    """
    odometry = odometry or OdometrySettings()
    scans, truth, info = read_sampled(path)
    period = 1.0 / float(info.get("frequency_hz") or 10.0)
    if len(scans) < 2:
        raise LidarEnhError(f"{path}: expected at least 2 sampled scans, found {len(scans)}")
    clouds = [(xyz, _unit_times(t, period)) for _, xyz, t in scans]
    poses, _ = register(clouds, odometry, downsample=False)
    stamps = np.array([s for s, _, _ in scans], np.int64)
    out = {"frames": len(poses), "points_per_frame": float(np.mean([len(c[0]) for c in clouds])),
           "poses": poses, "stamps_ns": stamps}
    if truth is not None:
        gt = truth.at(stamps, tolerance_s=gt_tolerance_s)
        errors, _, _ = trajectory_errors(poses, np.linalg.inv(gt[0]) @ gt,
                                         (stamps - stamps[0]) * 1e-9)
        out.update(errors.to_dict())
    return out
