"""run_kiss_icp: shipped and sampled-points modes, and scans KISS-ICP itself would choke on."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.sim.stream import simulate_scans


@pytest.fixture(scope="module")
def lab():
    """Eight lab-easy scans: (points, per-point seconds) and ground-truth poses."""
    clouds, poses = [], []
    for _, scan, _ in simulate_scans("lab-easy", 8, columns=512, workers=1):
        valid = scan.range_mm > 0
        t = scan.t_ns.astype(np.float64) * 1e-9
        clouds.append((scan.xyz[valid].astype(np.float64), t[valid]))
        poses.append(scan.pose)
    return clouds, np.array(poses)


def _relative_truth(poses: np.ndarray) -> np.ndarray:
    return np.linalg.inv(poses[0]) @ poses


def test_shipped_mode_follows_the_ground_truth(lab):
    clouds, poses = lab
    est = run_kiss_icp(clouds, max_range=50.0)
    truth = _relative_truth(poses)
    assert est.shape == (8, 4, 4)
    moved = np.linalg.norm(truth[-1, :3, 3])
    assert moved > 0.2
    assert np.linalg.norm(est[-1, :3, 3] - truth[-1, :3, 3]) < 0.25 * moved


@pytest.fixture
def map_updates(monkeypatch):
    """Every (map, points (N, 3)) that KISS-ICP's local map is updated with, seen
    through kiss_icp.mapping.VoxelHashMap so run_kiss_icp is driven only through its signature."""
    from kiss_icp.mapping import VoxelHashMap

    calls = []
    update = VoxelHashMap.update

    def recording_update(self, points, *args, **kwargs):
        calls.append((self, np.array(points)))
        return update(self, points, *args, **kwargs)

    monkeypatch.setattr(VoxelHashMap, "update", recording_update)
    return calls


def _sparse_without_stamps(clouds, step=40, scans=4):
    """~1.5k points a scan, as a keypoint sampler keeps; no stamps or all-zero ones (a cloud
    folder without a time field), so deskewing must be skipped and the map gets the raw points."""
    return [(p[::step], None if i % 2 else np.zeros(len(p[::step])))
            for i, (p, _) in enumerate(clouds[:scans])]


def _moved(sparse, poses) -> np.ndarray:
    """(N, 3) every input point moved into the world by its scan's estimated pose."""
    return np.concatenate([p @ pose[:3, :3].T + pose[:3, 3]
                           for (p, _), pose in zip(sparse, poses, strict=True)])


# KISS-ICP's map keeps up to 20 points a voxel, each at least voxel / sqrt(20) from the others
VOXEL = 0.25
RESOLUTION = VOXEL / np.sqrt(20)


def test_sampled_points_mode_keeps_every_input_point_in_the_map(lab, map_updates):
    from scipy.spatial import cKDTree

    sparse = _sparse_without_stamps(lab[0])
    est = run_kiss_icp(sparse, max_range=50.0, voxel_size=VOXEL, downsample=False)
    local_map = map_updates[-1][0]
    assert len(map_updates) == len(sparse) and all(m is local_map for m, _ in map_updates)
    # every raw input point (not voxelized, not deskewed) is offered to the map
    for (points, _), (_, offered) in zip(sparse, map_updates, strict=True):
        np.testing.assert_array_equal(offered, points)
    expected = _moved(sparse, est)
    _, per_voxel = np.unique(np.floor(expected / VOXEL), axis=0, return_counts=True)
    assert per_voxel.max() < 20  # premise: no voxel of this input fills up
    held = local_map.point_cloud()
    distance, _ = cKDTree(held).query(expected)
    assert distance[: len(sparse[0][0])].max() < 1e-6  # the first scan, point for point
    assert distance.max() < RESOLUTION  # later points are held or have a twin within 5.6 cm


def test_shipped_mode_maps_a_voxelized_subset(lab, map_updates):
    from scipy.spatial import cKDTree

    sparse = _sparse_without_stamps(lab[0])
    est = run_kiss_icp(sparse, max_range=50.0, downsample=True)  # 0.5 m voxels, as shipped
    offered = [len(points) for _, points in map_updates]
    assert all(n < 0.9 * len(p) for (p, _), n in zip(sparse, offered, strict=True))
    distance, _ = cKDTree(map_updates[-1][0].point_cloud()).query(_moved(sparse, est))
    assert (distance > 1e-6).mean() > 0.1  # input points missing from the map


def test_nan_points_and_empty_scans_are_tolerated(lab):
    clouds, _ = lab
    p, t = clouds[0]
    holes = p.copy()
    holes[::7] = np.nan  # an ouster-ros cloud read without filtering
    est = run_kiss_icp([(holes, t), (np.zeros((0, 3)), np.zeros(0)), clouds[1]], max_range=50.0)
    assert est.shape == (3, 4, 4) and np.isfinite(est).all()


def test_bad_inputs_are_one_sentence(lab):
    p, t = lab[0][0]
    with pytest.raises(LidarEnhError, match="one timestamp per point"):
        run_kiss_icp([(p, t[:-1])])
    with pytest.raises(LidarEnhError, match="max_range > min_range"):
        run_kiss_icp([(p, t)], max_range=1.0, min_range=2.0)


def test_one_registration_thread_is_bit_reproducible():
    """What eval/odometry.py's worker processes do: every registration at one thread gives
    the same poses to the bit. (In a process whose TBB pool already ran KISS-ICP on every
    core, later one-thread runs still differ by ~1e-16, so this runs in a fresh process.)"""
    import subprocess
    import sys

    from lidarenh.odometry.kiss import make_config
    from tests.conftest import ROOT

    assert make_config(50.0, 0.0, None, True, threads=1).registration.max_num_threads == 1
    code = """
import numpy as np
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.sim.stream import simulate_scans
clouds = []
for _, scan, _ in simulate_scans("lab-easy", 8, columns=512, workers=1):
    valid = scan.range_mm > 0
    t = scan.t_ns.astype(np.float64) * 1e-9
    clouds.append((scan.xyz[valid][::60].astype(np.float64), t[valid][::60]))
runs = [run_kiss_icp(clouds, max_range=50.0, downsample=False, threads=1) for _ in range(3)]
print(all(np.array_equal(r, runs[0]) for r in runs), np.isfinite(runs[0]).all())
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["True", "True"]
