"""Repeatability by reprojection: 1.0 on identical and exactly moved keypoints, falls past 3 px."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lidarenh.odometry.repeatability import repeatability, reproject, to_native


def _pose(x=0.0, y=0.0, yaw_deg=0.0):
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix()
    pose[:2, 3] = (x, y)
    return pose


def _keypoints(frame, n=300, seed=0):
    """Up to n native x/y keypoints on pixels with a return, >= 8 px apart (so a keypoint
    moved by 4 px cannot land near another one)."""
    rows, cols = np.meshgrid(
        np.arange(3, frame.shape[0], 8), np.arange(5, frame.shape[1], 10), indexing="ij"
    )
    rows, cols = rows.ravel(), cols.ravel()
    keep = frame.valid[rows, cols]
    rows, cols = rows[keep], cols[keep]
    pick = np.random.default_rng(seed).choice(len(rows), min(n, len(rows)), replace=False)
    return np.stack([cols[pick], rows[pick]], axis=1).astype(np.float64)


def test_frame_against_itself_is_one(room):
    frame = room(_pose())
    kp = _keypoints(frame)
    result = repeatability(kp, kp, frame, frame, np.eye(4))
    assert result.score == 1.0
    assert result.visible == 2 * len(kp)


def test_keypoints_moved_with_ground_truth_are_one(room):
    pose_a, pose_b = _pose(0.0, 0.0, 0.0), _pose(0.6, 0.3, 8.0)
    a, b = room(pose_a, 0), room(pose_b, 1)
    a_to_b = np.linalg.inv(pose_a) @ pose_b
    kp_a = _keypoints(a)
    moved, visible = reproject(kp_a, a, b, a_to_b)
    assert visible.mean() > 0.8  # most of the room stays in view; pillars occlude some
    kp_a, kp_b = kp_a[visible], moved[visible]
    one_way = repeatability(kp_a, kp_b, a, b, a_to_b, symmetric=False)
    assert one_way.score == 1.0
    both = repeatability(kp_a, kp_b, a, b, a_to_b)
    assert both.score > 0.99


def test_moving_keypoints_past_three_pixels_lowers_the_score(room):
    pose_a, pose_b = _pose(), _pose(0.5, -0.2, -5.0)
    a, b = room(pose_a, 0), room(pose_b, 1)
    a_to_b = np.linalg.inv(pose_a) @ pose_b
    kp_a = _keypoints(a, n=200)
    moved, visible = reproject(kp_a, a, b, a_to_b)
    kp_a, kp_b = kp_a[visible], moved[visible]
    shifted = kp_b + np.array([4.0, 0.0])  # 4 px in azimuth
    assert repeatability(kp_a, shifted, a, b, a_to_b, symmetric=False).score < 0.05
    near = kp_b + np.array([2.0, 0.0])  # within the 3 px radius
    assert repeatability(kp_a, near, a, b, a_to_b, symmetric=False).score == 1.0


def test_azimuth_wraps_around(room):
    frame = room(_pose())
    w = frame.shape[1]
    kp_a = np.array([[0.0, 10.0], [w - 1.0, 20.0]])
    kp_b = np.array([[w - 1.0, 10.0], [0.5, 20.0]])  # 1 and 1.5 px away across the seam
    assert repeatability(kp_a, kp_b, frame, frame, np.eye(4), symmetric=False).score == 1.0


def test_super_resolved_keypoints_map_to_native_pixels():
    kp = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [2047.0, 255.0]])
    native = to_native(kp, (256, 2048), (128, 1024))
    np.testing.assert_allclose(
        native, [[-0.25, -0.25], [0.25, 0.25], [0.75, 0.75], [1023.25, 127.25]]
    )


@pytest.mark.slow
def test_simulated_sequence_moved_keypoints_are_one_and_shifted_ones_fall(tmp_path):
    from lidarenh.io.sources import open_recording
    from lidarenh.sim import simulate_sequence

    bag = simulate_sequence("lab-easy", 3, sensor="os0-64", columns=512, out=tmp_path / "lab")
    rec = open_recording(bag)
    a, b = rec[0], rec[2]
    poses = rec.ground_truth.at([a.stamp_ns, b.stamp_ns])
    a_to_b = np.linalg.inv(poses[0]) @ poses[1]
    assert np.linalg.norm(a_to_b[:3, 3]) > 0.01  # the sensor moved
    kp_a = _keypoints(a)
    moved, visible = reproject(kp_a, a, b, a_to_b)
    assert visible.mean() > 0.7
    kp_a, kp_b = kp_a[visible], moved[visible]
    assert repeatability(kp_a, kp_b, a, b, a_to_b, symmetric=False).score == 1.0
    assert repeatability(kp_a, kp_b, a, b, a_to_b).score > 0.95
    shifted = kp_b + np.array([0.0, 4.0])  # 4 px down
    assert repeatability(kp_a, shifted, a, b, a_to_b, symmetric=False).score < 0.1
