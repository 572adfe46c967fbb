"""trajectory_errors (evo APE/RPE) on trajectories whose errors are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lidarenh.errors import LidarEnhError
from lidarenh.odometry.metrics import trajectory_errors


def _pose(x=0.0, y=0.0, z=0.0, yaw_rad=0.0) -> np.ndarray:
    """(4, 4) float64 world <- sensor: a yaw about z, then a translation in metres."""
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_euler("z", yaw_rad).as_matrix()
    pose[:3, 3] = (x, y, z)
    return pose


def _circle(n=12, radius_m=5.0) -> np.ndarray:
    """(n, 4, 4) poses on a circle in the xy plane, heading along the tangent."""
    angles = np.linspace(0.0, 1.5 * np.pi, n)
    return np.stack([_pose(radius_m * np.cos(a), radius_m * np.sin(a), 0.0, a + np.pi / 2)
                     for a in angles])


def _straight(n=10, step_m=1.0) -> np.ndarray:
    """(n, 4, 4) poses along x, no rotation: too straight for an SE(3) (Umeyama) alignment."""
    return np.stack([_pose(i * step_m) for i in range(n)])


def test_a_rigidly_moved_copy_has_no_error_after_se3_alignment():
    reference = _circle()
    offset = _pose(3.0, -2.0, 0.5, yaw_rad=0.4)  # the whole trajectory moved and turned
    estimate = offset @ reference
    errors, aligned, per_frame = trajectory_errors(estimate, reference)
    assert errors.alignment == "se3" and errors.frames == 12
    np.testing.assert_allclose(aligned, reference, atol=1e-9)
    for value in (errors.ape_trans_mean, errors.ape_trans_rmse, errors.ape_rot_mean,
                  errors.ape_rot_rmse, errors.rpe_trans_rmse, errors.rpe_rot_rmse):
        assert value == pytest.approx(0.0, abs=1e-6)
    assert per_frame.shape == (12,) and per_frame.max() < 1e-9


def test_an_offset_alignment_cannot_remove_is_reported_exactly():
    """A square path; the estimate is `h` above it at two opposite corners and `h` below at the
    other two. The offsets have zero mean and no linear correlation with x or y, so the
    Umeyama fit is the identity and every frame is `h` off: APE = h. Consecutive frames differ
    by 2h, 0, 2h in z: RPE RMSE = 2h sqrt(2/3)."""
    h = 0.3
    corners = [(1.0, 1.0, h), (1.0, -1.0, -h), (-1.0, 1.0, -h), (-1.0, -1.0, h)]
    reference = np.stack([_pose(x, y) for x, y, _ in corners])
    estimate = np.stack([_pose(x, y, z) for x, y, z in corners])
    errors, _, per_frame = trajectory_errors(estimate, reference)
    assert errors.alignment == "se3"
    np.testing.assert_allclose(per_frame, h, atol=1e-9)
    assert errors.ape_trans_mean == pytest.approx(h) and errors.ape_trans_rmse == pytest.approx(h)
    assert errors.rpe_trans_rmse == pytest.approx(2 * h * np.sqrt(2 / 3))
    assert errors.ape_rot_rmse == pytest.approx(0.0, abs=1e-6)


def test_constant_yaw_drift_on_a_straight_path_uses_the_first_pose():
    """The estimate turns by `d` each frame and then steps 1 m along its new heading, the
    reference goes straight along x: frame i is i*d off in heading, and the estimate lies on
    an arc, p_i = sum_k=1..i (cos kd, sin kd) = sin(i d/2) / sin(d/2) (cos((i+1) d/2),
    sin((i+1) d/2)). Each relative step is off by a rotation d and by the chord 2 sin(d/2)."""
    n, d = 10, np.deg2rad(2.0)
    reference = _straight(n)
    step = _pose(yaw_rad=d) @ _pose(1.0)
    estimate = np.stack([np.linalg.matrix_power(step, i) for i in range(n)])
    errors, aligned, per_frame = trajectory_errors(estimate, reference)
    assert errors.alignment == "origin"  # a straight reference: first-pose fallback
    np.testing.assert_allclose(aligned, estimate, atol=1e-12)  # both start at the identity
    i = np.arange(n)
    length = np.sin(i * d / 2) / np.sin(d / 2)
    arc = length[:, None] * np.stack([np.cos((i + 1) * d / 2), np.sin((i + 1) * d / 2)], axis=1)
    expected = np.hypot(arc[:, 0] - i, arc[:, 1])  # the reference is at (i, 0)
    np.testing.assert_allclose(per_frame, expected, atol=1e-9)
    assert errors.ape_trans_rmse == pytest.approx(np.sqrt(np.mean(expected**2)))
    heading_deg = np.rad2deg(i * d)
    assert errors.ape_rot_mean == pytest.approx(heading_deg.mean())  # = 2 deg x 4.5
    assert errors.ape_rot_rmse == pytest.approx(np.sqrt(np.mean(heading_deg**2)))
    assert errors.rpe_rot_rmse == pytest.approx(2.0)
    assert errors.rpe_trans_rmse == pytest.approx(2 * np.sin(d / 2))


def test_first_pose_fallback_keeps_a_later_jump_where_it_happened():
    """Straight path; the estimate jumps by a constant 0.5 m sideways after frame 0. Aligning
    the first poses keeps the whole jump: APE is 0.5 m on frames 1..n-1 (mean 0.5 (n-1)/n,
    RMSE 0.5 sqrt((n-1)/n)) and only the first relative step is off (RPE RMSE 0.5/sqrt(n-1))."""
    n, jump = 10, 0.5
    reference = _straight(n)
    estimate = reference.copy()
    estimate[1:, 1, 3] += jump
    errors, _, per_frame = trajectory_errors(estimate, reference)
    assert errors.alignment == "origin"
    np.testing.assert_allclose(per_frame, [0.0] + [jump] * (n - 1), atol=1e-12)
    assert errors.ape_trans_mean == pytest.approx(jump * (n - 1) / n)
    assert errors.ape_trans_rmse == pytest.approx(jump * np.sqrt((n - 1) / n))
    assert errors.rpe_trans_rmse == pytest.approx(jump / np.sqrt(n - 1))
    assert errors.ape_rot_mean == pytest.approx(0.0, abs=1e-6)


def test_custom_stamps_do_not_change_frame_by_frame_errors():
    reference = _straight(6)
    estimate = reference.copy()
    estimate[1:, 1, 3] += 0.2
    stamps = 100.0 + 0.1 * np.arange(6)  # seconds, as a recording's scan stamps
    by_index, _, _ = trajectory_errors(estimate, reference)
    by_stamp, _, _ = trajectory_errors(estimate, reference, stamps)
    assert by_stamp == by_index


@pytest.mark.parametrize("estimate, reference", [
    (np.eye(4)[None], np.eye(4)[None]),  # one pose
    (np.stack([np.eye(4)] * 3), np.stack([np.eye(4)] * 4)),  # different lengths
])
def test_too_short_or_unequal_trajectories_are_one_sentence(estimate, reference):
    with pytest.raises(LidarEnhError, match=">= 2 poses"):
        trajectory_errors(estimate, reference)
