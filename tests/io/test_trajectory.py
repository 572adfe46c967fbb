"""Trajectory side files (TUM, KITTI, TIERS csv, per-scan folders) and association by stamp."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lidarenh.errors import LidarEnhError
from lidarenh.io.trajectory import Trajectory, read_trajectory, write_kitti, write_tum
from tests.conftest import shared_path


def random_trajectory(n=20, seed=0, start_ns=1_634_567_890_123_456_789):
    rng = np.random.default_rng(seed)
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = Rotation.random(n, random_state=seed).as_matrix()
    poses[:, :3, 3] = np.cumsum(rng.normal(0, 0.3, (n, 3)), axis=0)
    stamps = start_ns + np.cumsum(rng.integers(90_000_000, 110_000_000, n))
    return Trajectory(stamps, poses, frame="test")


def test_tum_round_trip_keeps_stamps_to_the_nanosecond(tmp_path):
    traj = random_trajectory()
    back = read_trajectory(write_tum(traj, tmp_path / "gt.txt"))
    np.testing.assert_array_equal(back.stamps_ns, traj.stamps_ns)
    np.testing.assert_allclose(back.poses, traj.poses, atol=1e-12)
    assert read_trajectory(tmp_path / "gt.txt", format="tum").stamps_ns[0] == traj.stamps_ns[0]


def test_comma_separated_tum_without_header(tmp_path):
    traj = random_trajectory(4)
    text = write_tum(traj, tmp_path / "gt.txt").read_text().replace(" ", ",")
    (tmp_path / "gt.csv").write_text(text)
    back = read_trajectory(tmp_path / "gt.csv")
    np.testing.assert_array_equal(back.stamps_ns, traj.stamps_ns)
    np.testing.assert_allclose(back.poses, traj.poses, atol=1e-12)


def test_kitti_round_trip_with_given_or_index_stamps(tmp_path):
    traj = random_trajectory(7)
    path = write_kitti(traj, tmp_path / "poses.txt")
    assert len(path.read_text().splitlines()[0].split()) == 12
    back = read_trajectory(path, stamps_ns=traj.stamps_ns)
    np.testing.assert_allclose(back.poses, traj.poses, atol=1e-12)
    np.testing.assert_array_equal(back.stamps_ns, traj.stamps_ns)
    nominal = read_trajectory(path, frequency_hz=20.0)
    np.testing.assert_array_equal(nominal.stamps_ns, np.arange(7) * 50_000_000)
    with pytest.raises(LidarEnhError, match="one pose per stamp"):
        read_trajectory(path, stamps_ns=traj.stamps_ns[:5])


def test_tiers_csv_with_header_and_trailing_commas(tmp_path):
    rpy = np.array([[0.01, -0.02, 1.2], [0.015, -0.01, 1.25], [0.02, 0.0, 1.31]])
    quats = Rotation.from_euler("xyz", rpy).as_quat()
    lines = ["t, x, y, z, roll, pitch, yaw, qx, qy, qz, qw,"]
    for i, (angles, q) in enumerate(zip(rpy, quats, strict=True)):
        t = f"1644408282.{100000000 * (i + 1):09d}"
        lines.append(f"{t}, {0.1 * i:.6f}, {-0.05 * i:.6f}, 0.3, "
                     + ", ".join(f"{v:.9f}" for v in (*angles, *q)) + ",")
    (tmp_path / "gt.csv").write_text("\n".join(lines) + "\n")
    traj = read_trajectory(tmp_path / "gt.csv")
    assert len(traj) == 3
    assert traj.stamps_ns[0] == 1644408282_100000000
    np.testing.assert_allclose(traj.positions[2], [0.2, -0.1, 0.3])
    # the quaternion columns are used, and agree with the roll/pitch/yaw columns
    np.testing.assert_allclose(Rotation.from_matrix(traj.poses[:, :3, :3]).as_euler("xyz"), rpy,
                               atol=1e-7)


def test_tiers_csv_missing_column_names_the_columns_it_has(tmp_path):
    (tmp_path / "gt.csv").write_text("t, x, y, z, roll, pitch, yaw,\n1.0, 0, 0, 0, 0, 0, 0,\n")
    with pytest.raises(LidarEnhError, match="'qx'.*found columns t, x, y, z"):
        read_trajectory(tmp_path / "gt.csv")


def test_folder_of_per_scan_files_in_natural_order(tmp_path):
    traj = random_trajectory(12)
    folder = tmp_path / "poses"
    folder.mkdir()
    for i, pose in enumerate(traj.poses):
        if i % 2:  # 4x4 matrix over four lines
            text = "\n".join(" ".join(f"{v:.17g}" for v in row) for row in pose)
        else:  # 12 numbers on one line
            text = " ".join(f"{v:.17g}" for v in pose[:3].ravel())
        (folder / f"{i}.txt").write_text(text + "\n")
    back = read_trajectory(folder)
    np.testing.assert_allclose(back.poses, traj.poses, atol=1e-15)  # 10.txt after 9.txt


def test_malformed_files_raise_one_sentence(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2 3 4 5\n")
    with pytest.raises(LidarEnhError, match="8 \\(TUM\\) or 12 \\(KITTI\\)"):
        read_trajectory(bad)
    bad.write_text("0.0 1 2 3 0 0 0 1\n0.1 1 2 x 0 0 0 1\n")
    with pytest.raises(LidarEnhError, match="line 2"):
        read_trajectory(bad)
    bad.write_text("0.0 1 2 3 0 0 0 0\n")
    with pytest.raises(LidarEnhError, match="quaternion"):
        read_trajectory(bad)
    with pytest.raises(LidarEnhError, match="no such path"):
        read_trajectory(tmp_path / "missing.txt")


def test_association_interpolates_and_respects_the_tolerance():
    rot = Rotation.from_euler("z", [[0.0], [90.0]], degrees=True).as_matrix()
    poses = np.tile(np.eye(4), (2, 1, 1))
    poses[:, :3, :3] = rot
    poses[1, :3, 3] = [2.0, 0.0, 0.0]
    traj = Trajectory([1_000_000_000, 2_000_000_000], poses)
    mid = traj.at([1_500_000_000])[0]
    np.testing.assert_allclose(mid[:3, 3], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(Rotation.from_matrix(mid[:3, :3]).as_euler("xyz", degrees=True),
                               [0, 0, 45], atol=1e-9)
    # just outside the span but within tolerance: the end pose
    np.testing.assert_allclose(traj.at([2_030_000_000], tolerance_s=0.05)[0], poses[1])
    with pytest.raises(LidarEnhError, match="tolerance"):
        traj.at([2_100_000_000], tolerance_s=0.05)


def test_real_pose_folders_and_kitti_file():
    nuscenes = read_trajectory(shared_path("spinning/nuscenes/poses"))
    hilti = read_trajectory(shared_path("spinning/hilti/poses"))
    assert len(nuscenes) == 39 and len(hilti) == 30
    for traj in (nuscenes, hilti):
        rot = traj.poses[:, :3, :3]
        identity = np.tile(np.eye(3), (len(traj), 1, 1))
        np.testing.assert_allclose(rot @ rot.transpose(0, 2, 1), identity, atol=1e-6)
    city = read_trajectory(shared_path("ouster/OS-1-128_v2.3.0_1024x10_lb_n3_poses_kitti.txt"))
    np.testing.assert_allclose(city.positions[:, 0], [0.0, 0.245, 0.498], atol=0.01)
