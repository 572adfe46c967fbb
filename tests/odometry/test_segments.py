"""KITTI-style segment errors (lidarenh.odometry.segments)."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.odometry.segments import (
    KITTI_LENGTHS_M,
    describe_lengths,
    segment_errors,
    segment_lengths,
)


def _path(n: int, step_m: float, yaw_per_step_deg: float = 0.0) -> np.ndarray:
    """(n, 4, 4) poses driving forward `step_m` per frame, turning yaw_per_step_deg."""
    poses = np.tile(np.eye(4), (n, 1, 1))
    for i in range(1, n):
        yaw = np.radians(yaw_per_step_deg)
        step = np.eye(4)
        step[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]]
        step[0, 3] = step_m
        poses[i] = poses[i - 1] @ step
    return poses


def test_a_one_percent_scale_drift_is_one_percent_on_every_segment():
    gt = _path(250, 1.0, 0.3)
    est = gt.copy()
    est[:, :3, 3] *= 1.01
    seg = segment_errors(est, gt)
    assert seg.lengths_m == KITTI_LENGTHS_M[:2]  # a 249 m path: 100 and 200 m segments
    assert seg.trans_pct == pytest.approx(1.0, rel=0.02)
    assert seg.rot_deg_per_m == pytest.approx(0.0, abs=1e-6)


def test_a_heading_error_per_frame_is_its_rate_in_degrees_per_metre():
    gt = _path(120, 0.5)  # 59.5 m straight: lengths scaled to the path
    est = _path(120, 0.5, yaw_per_step_deg=0.01)  # 0.02 deg per metre of heading drift
    seg = segment_errors(est, gt)
    assert seg.lengths_m == tuple(round(59.5 * k / 10, 3) for k in range(1, 9))
    assert seg.rot_deg_per_m == pytest.approx(0.02, rel=0.05)
    assert seg.trans_pct > 0


def test_a_perfect_estimate_has_no_error_and_counts_its_segments():
    gt = _path(50, 0.4, 1.0)
    seg = segment_errors(gt, gt)
    assert seg.trans_pct == pytest.approx(0.0, abs=1e-9)
    assert seg.count.sum() > 50  # every frame starts segments of the lengths that fit
    assert seg.count[-1] == 0  # nothing starts at the last frame


def test_lengths_follow_the_devkit_on_long_paths_and_scale_on_short_ones():
    assert segment_lengths(1000.0) == KITTI_LENGTHS_M
    assert segment_lengths(450.0) == (100.0, 200.0, 300.0, 400.0)
    assert segment_lengths(11.3)[0] == pytest.approx(1.13)
    assert segment_lengths(0.0) == ()
    assert describe_lengths(segment_lengths(11.3)) == "1.13-9.04 m (8 lengths)"
