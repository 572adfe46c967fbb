"""KISS-ICP's trajectory of a recording written as a TUM file, for recordings without poses.

The downstream-aware objective's frame pairs (lidarenh.data.frame_pairs) need the relative
pose of consecutive scans. Where a recording has no ground truth, its KISS-ICP estimate (every
point with a pixel, KISS-ICP as shipped: its own voxelization and deskewing) stands in:
``estimate_trajectory(recording, "rec.kiss.tum")``, then ``data.pose_files: {rec: rec.kiss.tum}``.
An estimate is not ground truth: the pairs inherit its drift between consecutive scans.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.io.sources import open_recording
from lidarenh.io.trajectory import Trajectory, write_tum
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.odometry.registration import kiss_times, pixel_points
from lidarenh.odometry.settings import OdometrySettings


def estimate_trajectory(source: str | Path, out: str | Path,
                        odometry: OdometrySettings | None = None,
                        max_scans: int | None = None) -> Path:
    """Run KISS-ICP over `source`'s scans and write the poses (world = first scan) as TUM.

    Args:
        source: any recording open_recording reads.
        out: the TUM file to write (one line per scan, the scan's stamp).
        odometry: KISS-ICP settings (default OdometrySettings()).
        max_scans: the first scans only.

    Returns:
        `out`.
    """
    odometry = odometry or OdometrySettings()
    rec = open_recording(source)
    n = len(rec) if max_scans is None else min(len(rec), int(max_scans))
    if n == 0:
        raise LidarEnhError(f"{source}: expected scans to estimate a trajectory from, found none")
    stamps: list[int] = []

    def clouds():
        for i in range(n):
            frame = rec[i]
            stamps.append(int(frame.stamp_ns))
            xyz, t = pixel_points(frame)
            yield xyz, kiss_times(frame, t)

    poses = run_kiss_icp(clouds(), max_range=odometry.max_range, min_range=odometry.min_range,
                         voxel_size=odometry.voxel, downsample=True, deskew=odometry.deskew,
                         threads=odometry.threads)
    name = Path(source).name
    return write_tum(Trajectory(np.array(stamps), poses, f"KISS-ICP estimate of {name}"), out)
