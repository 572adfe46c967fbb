"""`open_recording` picks the reader by content and passes only the options it takes."""

from __future__ import annotations

import pickle
import shutil

import numpy as np
import pytest

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.clouds.folder import CloudFolderRecording
from lidarenh.io.clouds.pcd import write_pcd
from lidarenh.io.sources import detect_kind, open_recording
from tests.conftest import shared_path


@pytest.mark.parametrize("relative, kind", [
    ("bags/os1-128-city-3scans.bag", "bag"),
    ("bags/os0-128-lab-2scans", "bag"),
    ("bags/os0-128-lab-2scans/metadata.yaml", "bag"),
    ("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap", "ouster"),
    ("ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf", "ouster"),
    ("spinning/nuscenes", "clouds"),
    ("spinning/hilti/clouds", "clouds"),
    ("spinning/kitti-raw-intensity/clouds/0000000003.pcd", "clouds"),
])
def test_real_recordings_are_recognised_by_content(relative, kind):
    assert detect_kind(shared_path(relative)) == kind


def test_content_wins_over_the_suffix(tmp_path):
    renamed = tmp_path / "scan.data"
    shutil.copy(shared_path("bags/os1-128-city-3scans.bag"), renamed)
    assert detect_kind(renamed) == "bag"
    (tmp_path / "old.bag").write_bytes(b"#ROSBAG V1.2\n" + bytes(100))
    with pytest.raises(LidarEnhError, match="old.bag: expected a ROS1 bag .* version V1.2"):
        detect_kind(tmp_path / "old.bag")
    (tmp_path / "notes.txt").write_text("hello\n")
    with pytest.raises(LidarEnhError, match="found a folder holding only notes.txt"):
        open_recording(tmp_path)


def test_a_single_cloud_file_is_a_one_scan_recording(tmp_path):
    rng = np.random.default_rng(0)
    pts = np.zeros(3000, [("x", "f4"), ("y", "f4"), ("z", "f4"), ("intensity", "f4")])
    az, el = rng.uniform(-np.pi, np.pi, 3000), np.deg2rad(rng.integers(-8, 8, 3000) * 2.0)
    pts["x"] = 10 * np.cos(el) * np.cos(az)
    pts["y"] = 10 * np.cos(el) * np.sin(az)
    pts["z"] = 10 * np.sin(el)
    pts["intensity"] = rng.uniform(0, 1, 3000)
    rec = open_recording(write_pcd(tmp_path / "one.pcd", pts), rows=8, columns=512)
    assert isinstance(rec, CloudFolderRecording) and len(rec) == 1
    frame = rec[0].validate()
    assert frame.shape == (8, 512) and frame.channels_present() == ["range", "signal"]


def test_options_must_fit_the_reader(tmp_path):
    with pytest.raises(ConfigError, match="'topic' does not apply to point clouds"):
        open_recording(shared_path("spinning/hilti"), topic="/points")
    with pytest.raises(ConfigError, match="'rows' does not apply to a ROS bag"):
        open_recording(shared_path("bags/os1-128-city-3scans.bag"), rows=64)


def test_a_side_file_replaces_the_folders_poses(tmp_path):
    side = tmp_path / "gt.txt"
    side.write_text("".join(f"{0.1 * i:.1f} {i} 0 0 0 0 0 1\n" for i in range(30)))
    rec = open_recording(shared_path("spinning/hilti"), ground_truth=side, gt_tolerance_s=0.01)
    np.testing.assert_allclose(rec.ground_truth.positions[:, 0], np.arange(30))
    assert rec.gt_tolerance_s == 0.01
    # the scans had no stamps of their own: one stamped pose each dates them
    assert rec[29].stamp_ns == 2_900_000_000
    assert rec.describe()["stamps"] == "from the stamps of gt.txt"


def test_a_side_file_gives_an_osf_its_poses():
    osf = shared_path("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf")
    poses = shared_path("ouster/OS-1-128_v2.3.0_1024x10_lb_n3_poses_kitti.txt")
    rec = open_recording(osf, ground_truth=poses)
    truth = rec.ground_truth
    assert len(truth) == 3 and truth.frame == str(poses)
    np.testing.assert_array_equal(truth.stamps_ns, [f.stamp_ns for f in rec])
    assert "side file" in rec.describe()["ground_truth"]
    # DataLoader workers get recordings by pickle
    again = pickle.loads(pickle.dumps(rec))
    np.testing.assert_array_equal(again[2].range, rec[2].range)
    np.testing.assert_array_equal(again.ground_truth.poses, truth.poses)
