"""Repeatability by reprojection against oracles that do not reproject: a rotation by whole
columns (hand-computed scores) and a 3D nearest-neighbour search."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lidarenh.odometry.repeatability import repeatability, to_native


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


def _yawed(columns: int, width: int) -> np.ndarray:
    """A pure rotation about the sensor's z axis by exactly `columns` column steps: the room
    seen from it is the first view rolled by `columns` columns (checked in the test)."""
    return _pose(yaw_deg=columns * 360.0 / width)


def _nearest_pixels(kp_a, a, b, pose_a, pose_b):
    """Oracle independent of `reproject`: for each keypoint of A, the x/y of B's pixel whose
    world point is nearest to A's world point, and whether it is within 5 % of the range (seen by
    B, not occluded: returns are ~0.01 x range apart). A brute-force 3D search, no projection."""
    from scipy.spatial import cKDTree

    rows, cols = kp_a[:, 1].astype(int), kp_a[:, 0].astype(int)
    world_a = a.xyz[rows, cols] @ pose_a[:3, :3].T + pose_a[:3, 3]
    b_valid = np.argwhere(b.valid)  # (M, 2) row/col of B's returns
    world_b = b.xyz[b.valid] @ pose_b[:3, :3].T + pose_b[:3, 3]
    dist, nearest = cKDTree(world_b).query(world_a)
    return b_valid[nearest][:, ::-1].astype(np.float64), dist < 0.05 * a.range[rows, cols]


def test_frame_against_itself_is_one(room):
    frame = room(_pose())
    kp = _keypoints(frame)
    result = repeatability(kp, kp, frame, frame, np.eye(4))
    assert result.score == 1.0
    assert result.visible == 2 * len(kp)


def test_rotation_by_whole_columns_has_hand_computed_score(room):
    """Yaw by 7 column steps: every pixel moves 7 columns, so B's keypoints are A's shifted by 7
    (mod W). Moving 50 of the 200 by 4 rows (grid rows are 8 apart) unmatches exactly those 50
    in both directions: score = 150 / 200."""
    a = room(_pose(), 0)
    w = a.shape[1]
    b = room(_yawed(7, w), 1)
    assert np.array_equal(b.range, np.roll(a.range, 7, axis=1))  # the oracle's premise
    kp_a = _keypoints(a, n=200)
    kp_b = kp_a + np.array([7.0, 0.0])
    kp_b[:, 0] %= w
    a_to_b = _yawed(7, w)  # pose of B in A's frame (A is at the origin)
    exact = repeatability(kp_a, kp_b, a, b, a_to_b)
    assert (exact.score, exact.repeated, exact.visible) == (1.0, 400, 400)
    kp_b[:50, 1] += 4.0
    one_way = repeatability(kp_a, kp_b, a, b, a_to_b, symmetric=False)
    assert (one_way.repeated, one_way.visible) == (150, 200)
    both = repeatability(kp_a, kp_b, a, b, a_to_b)
    assert (both.repeated, both.visible, both.score) == (300, 400, 0.75)
    # the wrong sense of rotation puts every keypoint 14 columns from its match
    assert repeatability(kp_a, kp_b, a, b, np.linalg.inv(a_to_b)).score < 0.05


def test_translated_sensor_against_a_3d_nearest_neighbour_oracle(room):
    pose_a, pose_b = _pose(0.0, 0.0, 0.0), _pose(0.6, 0.3, 8.0)
    a, b = room(pose_a, 0), room(pose_b, 1)
    a_to_b = np.linalg.inv(pose_a) @ pose_b
    kp_a = _keypoints(a)
    kp_b, seen = _nearest_pixels(kp_a, a, b, pose_a, pose_b)
    assert seen.mean() > 0.9  # most of the room stays in view; pillars occlude some
    kp_a, kp_b = kp_a[seen], kp_b[seen]
    assert repeatability(kp_a, kp_b, a, b, a_to_b, symmetric=False).score > 0.98
    # 4 px in azimuth is past the 3 px radius (grid columns are 10 apart)
    shifted = kp_b + np.array([4.0, 0.0])
    assert repeatability(kp_a, shifted, a, b, a_to_b, symmetric=False).score < 0.05
    # a wrong ground truth (B thought to be 1 m further along x) breaks the matches
    wrong = a_to_b @ _pose(1.0, 0.0, 0.0)
    assert repeatability(kp_a, kp_b, a, b, wrong, symmetric=False).score < 0.5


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
    kp_b, seen = _nearest_pixels(kp_a, a, b, poses[0], poses[1])
    assert seen.mean() > 0.7
    kp_a, kp_b = kp_a[seen], kp_b[seen]
    assert repeatability(kp_a, kp_b, a, b, a_to_b, symmetric=False).score > 0.95
    assert repeatability(kp_a, kp_b, a, b, a_to_b).score > 0.9
    shifted = kp_b + np.array([0.0, 4.0])  # 4 px down
    assert repeatability(kp_a, shifted, a, b, a_to_b, symmetric=False).score < 0.1
