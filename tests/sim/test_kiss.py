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


def test_sampled_points_mode_registers_every_point(lab):
    clouds, _ = lab
    sparse = [(p[::40], t[::40]) for p, t in clouds]  # ~1.5k points, like a keypoint sampler
    est = run_kiss_icp(sparse, max_range=50.0, downsample=False)
    assert est.shape == (8, 4, 4) and np.isfinite(est).all()


def test_scans_without_usable_timestamps_are_not_deskewed(lab):
    clouds, _ = lab
    flat = [(p, np.zeros(len(p))) for p, _ in clouds[:3]]  # equal stamps: deskew would crash
    none = [(p, None) for p, _ in clouds[:3]]
    a = run_kiss_icp(flat, max_range=50.0, deskew=True)
    b = run_kiss_icp(none, max_range=50.0, deskew=True)
    np.testing.assert_allclose(a, b)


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
