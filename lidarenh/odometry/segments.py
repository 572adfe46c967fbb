"""KITTI-style segment errors: translation % and rotation deg/m over path segments.

As the KITTI odometry devkit (Geiger et al. 2012, ``evaluate_odometry.cpp``) computes them:
for a start frame and a segment length L, the segment ends at the first frame whose
ground-truth path distance from the start exceeds L; the error pose is
``inv(inv(est_a) est_b) @ inv(gt_a) gt_b``; its translation norm / L (x 100 for %) and rotation
angle / L (deg/m) are the segment's errors; the figure is their mean over every segment.
Trajectories are compared unaligned (both start at the first scan), as the devkit does.

Lengths: the devkit's 100, 200, ..., 800 m where the ground-truth path is at least
:data:`KITTI_MIN_PATH_M` long (longer ones than the path are skipped, as the devkit skips
them); on shorter recordings 10 %, 20 %, ..., 80 % of the path, so a 11 m sequence is scored
over 1.1-9 m segments (stated in every table header). Every frame starts segments (the devkit
uses every 10th), so short recordings keep enough segments to bootstrap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KITTI_LENGTHS_M = (100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0)
KITTI_MIN_PATH_M = 200.0


@dataclass
class SegmentErrors:
    """Per start frame: summed translation error ratio and rotation error (deg/m) of its
    segments and their number, (N,) each; the lengths used (m) and the path length (m)."""

    trans_sum: np.ndarray
    rot_sum: np.ndarray
    count: np.ndarray
    lengths_m: tuple[float, ...]
    path_m: float

    @property
    def trans_pct(self) -> float:
        """Mean translation error over all segments, % of the segment length."""
        n = self.count.sum()
        return float(100.0 * self.trans_sum.sum() / n) if n else float("nan")

    @property
    def rot_deg_per_m(self) -> float:
        """Mean rotation error over all segments, degrees per metre."""
        n = self.count.sum()
        return float(self.rot_sum.sum() / n) if n else float("nan")


def path_distances(poses: np.ndarray) -> np.ndarray:
    """Cumulative path length (N,) metres along the positions of (N, 4, 4) poses."""
    steps = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def segment_lengths(path_m: float) -> tuple[float, ...]:
    """The devkit's lengths that fit a path of `path_m` metres, or 10..80 % of a short path."""
    if path_m >= KITTI_MIN_PATH_M:
        return tuple(length for length in KITTI_LENGTHS_M if length < path_m)
    return tuple(round(path_m * k / 10.0, 3) for k in range(1, 9)) if path_m > 0 else ()


def describe_lengths(lengths: tuple[float, ...]) -> str:
    """'1.13-9.04 m (8 lengths)', for table headers."""
    if not lengths:
        return "no segment (the path is too short)"
    return f"{lengths[0]:g}-{lengths[-1]:g} m ({len(lengths)} lengths)"


def _rotation_deg(r: np.ndarray) -> np.ndarray:
    """Rotation angle (deg) of (M, 3, 3) rotation matrices."""
    cos = np.clip((np.trace(r, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def segment_errors(estimate: np.ndarray, reference: np.ndarray) -> SegmentErrors:
    """Segment errors of `estimate` against `reference`, both (N, 4, 4) from the first scan."""
    est, ref = np.asarray(estimate, float), np.asarray(reference, float)
    n = len(ref)
    dist = path_distances(ref)
    lengths = segment_lengths(float(dist[-1]))
    trans, rot, count = np.zeros(n), np.zeros(n), np.zeros(n)
    starts = np.arange(n)
    for length in lengths:
        ends = np.searchsorted(dist, dist + length, side="right")  # first frame beyond L
        ok = ends < n
        a, b = starts[ok], ends[ok]
        if len(a) == 0:
            continue
        d_est = np.linalg.inv(est[a]) @ est[b]
        d_ref = np.linalg.inv(ref[a]) @ ref[b]
        err = np.linalg.inv(d_est) @ d_ref
        trans[a] += np.linalg.norm(err[:, :3, 3], axis=1) / length
        rot[a] += _rotation_deg(err[:, :3, :3]) / length
        count[a] += 1.0
    return SegmentErrors(trans, rot, count, lengths, float(dist[-1]))
