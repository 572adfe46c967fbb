"""KISS-ICP (PRBonn/kiss-icp) over a stream of scans, as shipped or in sampled-points mode.

``downsample=True`` is KISS-ICP as shipped: it voxelizes each input scan (0.5 x and 1.5 x the
voxel size) before registration. ``downsample=False`` is the paper's sampled-points mode: the
few points a keypoint sampler kept are all registered and all go into the map (the map's own
voxel grid and its points-per-voxel limit are unchanged). That mode replaces
``KissICP.voxelize`` on the instance, an internal of kiss-icp 1.x (pinned ``<2``); every frame
checks that the replacement was really called and that the local map was offered the whole
frame (:class:`SampledMode`), so a release that registers differently fails in one sentence
instead of silently running the shipped mode.

Deskewing needs per-point timestamps that actually vary; a scan without them (None, or all
equal, e.g. a cloud folder without a time field) is registered without deskewing, because
KISS-ICP's deskewer divides by the timestamp spread and takes the process down otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from lidarenh.errors import LidarEnhError


def make_config(
    max_range: float,
    min_range: float,
    voxel_size: float | None,
    deskew: bool,
    threads: int = 0,
):
    """A KISSConfig from plain values; voxel size defaults to max_range / 100 as KISS-ICP's
    ``load_config`` does (a bare KISSConfig would leave it None). `threads`: registration
    threads (0 = every core, as shipped)."""
    from kiss_icp.config import KISSConfig
    from kiss_icp.config.config import DataConfig, MappingConfig, RegistrationConfig

    if max_range <= min_range:
        raise LidarEnhError(
            f"KISS-ICP: expected max_range > min_range, found {max_range} <= {min_range}"
        )
    voxel = float(voxel_size) if voxel_size else float(max_range) / 100.0
    return KISSConfig(
        data=DataConfig(max_range=float(max_range), min_range=float(min_range), deskew=deskew),
        mapping=MappingConfig(voxel_size=voxel),
        registration=RegistrationConfig(max_num_threads=int(threads)),
    )


def run_kiss_icp(
    scans: Iterable[tuple[np.ndarray, np.ndarray | None]],
    *,
    max_range: float = 100.0,
    min_range: float = 0.0,
    voxel_size: float | None = None,
    downsample: bool = True,
    deskew: bool = True,
    threads: int = 0,
) -> np.ndarray:
    """Register scans one after another and return the estimated sensor poses.

    Args:
        scans: (points (N, 3) float64 sensor frame metres, timestamps (N,) float64 per point
            or None). Timestamps may be seconds from scan start or normalised to [0, 1]
            (KISS-ICP normalises them); filter them together with the points.
        max_range, min_range: KISS-ICP's range crop, metres.
        voxel_size: map voxel size in metres (None: max_range / 100).
        downsample: False disables KISS-ICP's voxelization of the input scan.
        deskew: motion-compensate scans that carry usable timestamps.
        threads: registration threads, 0 = every core (KISS-ICP's default). With several
            threads the order of its parallel sums varies, so poses differ between runs by
            ~1e-15 m, which a diverging trajectory grows to metres. 1 is bit-reproducible in
            a process whose KISS-ICP runs all use 1 (after a run on every core, TBB's pool
            keeps varying the order), as in eval/odometry.py's worker processes.

    Returns:
        (M, 4, 4) float64 poses, world = first scan's frame, one per input scan.
    """
    from kiss_icp.kiss_icp import KissICP
    from kiss_icp.preprocess import get_preprocessor

    config = make_config(max_range, min_range, voxel_size, deskew, threads)
    odometry = KissICP(config)
    plain = get_preprocessor(make_config(max_range, min_range, voxel_size, False, threads))
    skewed = odometry.preprocessor
    sampled = None if downsample else SampledMode(odometry)
    poses = []
    for i, (points, stamps) in enumerate(scans):
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        ok = np.isfinite(pts).all(axis=1)
        if stamps is None:
            t = np.zeros(len(pts))
        else:
            t = np.asarray(stamps, dtype=np.float64).reshape(-1)
            if len(t) != len(ok):
                raise LidarEnhError(
                    f"KISS-ICP scan {i}: expected one timestamp per point ({len(ok)}), "
                    f"found {len(t)}"
                )
        pts, t = pts[ok], np.ascontiguousarray(t[ok])
        usable = deskew and len(t) > 1 and float(np.ptp(t)) > 0.0
        odometry.preprocessor = skewed if usable else plain
        if len(pts) == 0:
            # nothing to register: keep the constant-velocity prediction
            odometry.last_pose = odometry.last_pose @ odometry.last_delta
            poses.append(odometry.last_pose.copy())
            continue
        odometry.register_frame(pts, t)
        if sampled is not None:
            sampled.check(i)
        poses.append(odometry.last_pose.copy())
    return np.array(poses).reshape(-1, 4, 4)


class SampledMode:
    """Sampled-points mode on one KissICP: registration and map get every input point.

    Replaces the instance's ``voxelize`` (kiss-icp 1.x calls ``self.voxelize(frame)`` in
    ``register_frame``) by the identity and wraps its local map's ``update`` to count what it
    is given; :meth:`check` after each ``register_frame`` proves both happened for that frame.
    """

    def __init__(self, odometry):
        self.voxelized: int | None = None  # points the replaced voxelize got, this frame
        self.mapped: int | None = None  # points the map update got, this frame
        odometry.voxelize = self.voxelize
        update = odometry.local_map.update

        def counted_update(points, *args, **kwargs):
            self.mapped = len(points)
            return update(points, *args, **kwargs)

        odometry.local_map.update = counted_update

    def voxelize(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(source, map points) = the whole preprocessed frame (N, 3), for both."""
        self.voxelized = len(frame)
        return frame, frame

    def check(self, scan: int) -> None:
        """LidarEnhError unless the last register_frame went through the bypass whole."""
        voxelized, mapped = self.voxelized, self.mapped
        self.voxelized = self.mapped = None
        if voxelized is not None and mapped == voxelized:
            return
        from importlib.metadata import version

        what = ("never called the voxelization lidarenh replaces" if voxelized is None
                else f"mapped {mapped} of the {voxelized} points of the frame")
        raise LidarEnhError(
            f"KISS-ICP {version('kiss-icp')}: sampled-points mode did not take on scan {scan} "
            f"(register_frame {what}); expected kiss-icp>=1.0,<2 as pyproject.toml pins"
        )
