"""The KITTI odometry layout: velodyne .bin scans, times.txt, camera poses moved by calib Tr."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lidarenh.cli import main as lidarenh_main
from lidarenh.errors import LidarEnhWarning
from lidarenh.io.clouds.files import KITTI_DTYPE, read_cloud
from lidarenh.io.clouds.folder import open_cloud_folder
from lidarenh.io.clouds.kitti import camera_poses_to_lidar, read_calib_tr
from lidarenh.io.sources import open_recording
from lidarenh.io.trajectory import Trajectory
from tests.conftest import shared_path

SCANS = 6  # of the 22 shared KITTI scans: enough for a trajectory, quick to project


def kitti_tr() -> np.ndarray:
    """A non-trivial lidar -> camera transform like KITTI's: axes swapped (camera z forward,
    y down), a small tilt, and the camera 27 cm ahead of and 8 cm below the lidar."""
    swap = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    tilt = Rotation.from_euler("xyz", [0.4, -0.7, 1.1], degrees=True).as_matrix()
    tr = np.eye(4)
    tr[:3, :3] = tilt @ swap
    tr[:3, 3] = [-0.004, -0.076, -0.272]
    return tr


def lidar_trajectory(n: int) -> np.ndarray:
    """(n, 4, 4) lidar poses in the frame of the first scan: driving forward 0.6 m a scan
    while turning, climbing a little and rolling (every axis of the transform exercised)."""
    poses = np.tile(np.eye(4), (n, 1, 1))
    for i in range(n):
        poses[i, :3, :3] = Rotation.from_euler("zyx", [3.0 * i, 0.5 * i, -0.3 * i],
                                               degrees=True).as_matrix()
        poses[i, :3, 3] = [0.6 * i, 0.05 * i * i, 0.02 * i]
    return poses


def write_poses(path, poses: np.ndarray) -> None:
    path.write_text("".join(" ".join(f"{v:.12e}" for v in p[:3].ravel()) + "\n" for p in poses))


def write_calib(path, tr: np.ndarray | None) -> None:
    p0 = "P0: 7.18856e+02 0 6.071928e+02 0 0 7.18856e+02 1.852157e+02 0 0 0 1 0\n"
    lines = [p0, p0.replace("P0", "P1"), p0.replace("P0", "P2"), p0.replace("P0", "P3")]
    if tr is not None:
        lines.append("Tr: " + " ".join(f"{v:.12e}" for v in tr[:3].ravel()) + "\n")
    path.write_text("".join(lines))


@pytest.fixture
def kitti_dataset(tmp_path):
    """dataset/sequences/04/{velodyne/*.bin, times.txt, calib.txt} and dataset/poses/04.txt
    from the shared HDL-64E scans; returns (dataset folder, lidar poses, Tr)."""
    clouds = shared_path("spinning/kitti-raw-intensity/clouds")
    seq = tmp_path / "dataset" / "sequences" / "04"
    (seq / "velodyne").mkdir(parents=True)
    for i, pcd in enumerate(sorted(clouds.glob("*.pcd"))[:SCANS]):
        points = read_cloud(pcd)
        scan = np.empty(len(points), KITTI_DTYPE)
        for name in ("x", "y", "z", "intensity"):
            scan[name] = points[name]
        scan.tofile(seq / "velodyne" / f"{i:06d}.bin")
    (seq / "times.txt").write_text("".join(f"{0.103 * i:.6e}\n" for i in range(SCANS)))
    tr = kitti_tr()
    write_calib(seq / "calib.txt", tr)
    lidar = lidar_trajectory(SCANS)
    (tmp_path / "dataset" / "poses").mkdir()
    write_poses(tmp_path / "dataset" / "poses" / "04.txt", tr @ lidar @ np.linalg.inv(tr))
    return tmp_path / "dataset", lidar, tr


def test_tr_moves_camera_poses_into_the_lidar_frame():
    tr, lidar = kitti_tr(), lidar_trajectory(4)
    camera = tr @ lidar @ np.linalg.inv(tr)
    assert not np.allclose(camera, lidar, atol=1e-2)  # the transform is not the identity
    np.testing.assert_allclose(camera_poses_to_lidar(camera, tr), lidar, atol=1e-12)


def test_a_sequence_folder_opens_with_lidar_poses(kitti_dataset):
    dataset, lidar, _ = kitti_dataset
    rec = open_recording(dataset / "sequences" / "04")
    assert len(rec) == SCANS
    np.testing.assert_allclose(rec.ground_truth.poses, lidar, atol=1e-6)
    # stamps from times.txt (seconds from the sequence start)
    np.testing.assert_array_equal(rec.ground_truth.stamps_ns, np.round(
        np.arange(SCANS) * 0.103e9).astype(np.int64))
    frame = rec[2]
    assert frame.signal is not None  # remission became the signal channel
    points = np.fromfile(dataset / "sequences" / "04" / "velodyne" / "000002.bin", KITTI_DTYPE)
    hit = frame.point_index >= 0
    np.testing.assert_array_equal(frame.signal[hit], points["intensity"][frame.point_index[hit]])
    facts = rec.describe()
    assert "KITTI odometry sequence 04" in facts["format"]
    assert "lidar frame" in facts["ground_truth"]


def test_a_truncated_scan_is_skipped_and_the_poses_stay_with_their_scans(kitti_dataset):
    dataset, lidar, _ = kitti_dataset
    scan = dataset / "sequences" / "04" / "velodyne" / "000001.bin"
    scan.write_bytes(scan.read_bytes()[:-5])  # half a point short: cut while being written
    with pytest.warns(LidarEnhWarning, match="000001.bin: scan skipped .*multiple of 16"):
        rec = open_recording(dataset / "sequences" / "04")
    assert len(rec) == SCANS - 1 and [f.name for f, _ in rec.skipped] == ["000001.bin"]
    kept = [i for i in range(SCANS) if i != 1]
    np.testing.assert_allclose(rec.ground_truth.poses, lidar[kept], atol=1e-6)
    assert rec[1].source.endswith("000002.bin")


def test_the_dataset_folder_opens_with_a_sequence_option(kitti_dataset):
    dataset, lidar, _ = kitti_dataset
    for rec in (open_recording(dataset, sequence=4), open_recording(f"{dataset}?seq=04")):
        assert rec.path.name == "04" and len(rec) == SCANS
        np.testing.assert_allclose(rec.ground_truth.poses, lidar, atol=1e-6)


def test_info_of_the_sequence(kitti_dataset, capsys):
    dataset, _, _ = kitti_dataset
    assert lidarenh_main(["info", f"{dataset}?seq=04"]) == 0
    out = capsys.readouterr().out
    assert "KITTI odometry sequence 04" in out
    assert f"{SCANS} poses" in out and "left-camera poses moved into the lidar frame" in out


def test_calib_beside_per_scan_pose_files_is_applied(tmp_path):
    """A folder of clouds with poses/0.txt ... and calib.txt among them (camera poses)."""
    clouds = shared_path("spinning/kitti-raw-intensity/clouds")
    scans = tmp_path / "scans"
    (scans / "clouds").mkdir(parents=True)
    (scans / "poses").mkdir()
    tr, lidar = kitti_tr(), lidar_trajectory(3)
    for i, pcd in enumerate(sorted(clouds.glob("*.pcd"))[:3]):
        (scans / "clouds" / f"{i}.pcd").symlink_to(pcd)
        write_poses(scans / "poses" / f"{i}.txt", (tr @ lidar[i] @ np.linalg.inv(tr))[None])
    write_calib(scans / "poses" / "calib.txt", tr)
    rec = open_cloud_folder(scans)
    assert isinstance(rec.ground_truth, Trajectory) and len(rec.ground_truth) == 3
    np.testing.assert_allclose(rec.ground_truth.poses, lidar, atol=1e-6)
    assert lidarenh_main(["info", str(scans)]) == 0


def test_fewer_poses_than_scans_is_one_sentence(kitti_dataset, capsys):
    dataset, lidar, tr = kitti_dataset
    write_poses(dataset / "poses" / "04.txt", (tr @ lidar @ np.linalg.inv(tr))[:-2])
    assert lidarenh_main(["info", str(dataset / "sequences" / "04")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "04.txt" in err
    assert f"one camera pose per scan ({SCANS} scans" in err and f"{SCANS - 2} poses" in err


def test_a_calib_without_tr_is_one_sentence(kitti_dataset, capsys):
    dataset, _, _ = kitti_dataset
    calib = dataset / "sequences" / "04" / "calib.txt"
    write_calib(calib, None)
    assert lidarenh_main(["info", str(calib.parent)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "calib.txt" in err and "'Tr:'" in err
    assert "only P0, P1, P2, P3" in err
    with pytest.raises(Exception, match="Tr:"):
        read_calib_tr(calib)


def test_several_sequences_need_a_choice(kitti_dataset, capsys):
    dataset, _, _ = kitti_dataset
    other = dataset / "sequences" / "07" / "velodyne"
    other.mkdir(parents=True)
    assert lidarenh_main(["info", str(dataset)]) == 2
    err = capsys.readouterr().err
    assert "04, 07" in err and "seq=" in err
    assert lidarenh_main(["info", f"{dataset}?seq=09"]) == 2
    assert "sequence 09" in capsys.readouterr().err


def test_a_sequence_of_the_dataset_is_a_training_source(kitti_dataset, tmp_path):
    from lidarenh.data.store import PreparedStore, prepare_store

    dataset, _, _ = kitti_dataset
    out = prepare_store([f"{dataset}?seq=04"], tmp_path / "store", holdout="dataset:5",
                        progress=False)
    (rec,) = PreparedStore(out).recordings
    assert rec.shape[0] == SCANS and rec.split[-1] == "val" and "signal" in rec.channels
    assert rec.stamps_ns[1] == 103_000_000  # from times.txt
