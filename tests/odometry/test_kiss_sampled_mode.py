"""The sampled-points patch of KISS-ICP is checked at run time: a release that no longer goes
through ``KissICP.voxelize`` (or maps fewer points) is one sentence, not the shipped mode."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.odometry.kiss import run_kiss_icp


def room_scans(scans: int = 3, points: int = 600, step_m: float = 0.05, seed: int = 0):
    """Sparse points on the walls, floor and ceiling of a 10 x 8 x 3 m room seen from a sensor
    moving `step_m` along x per scan: [(points (N, 3) float64 m, None)], sensor frame."""
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(-1, 1, (2, points))
    face = rng.integers(0, 6, points)
    half = np.array([5.0, 4.0, 1.5])
    world = np.zeros((points, 3))
    for axis in range(3):
        for sign, f in ((-1, 2 * axis), (1, 2 * axis + 1)):
            on = face == f
            others = [a for a in range(3) if a != axis]
            world[on, axis] = sign * half[axis]
            world[on, others[0]] = u[on] * half[others[0]]
            world[on, others[1]] = v[on] * half[others[1]]
    return [(world - np.array([i * step_m, 0.0, 0.0]), None) for i in range(scans)]


def test_sampled_mode_runs_on_the_installed_kiss_icp():
    scans = room_scans()
    poses = run_kiss_icp(scans, max_range=20.0, voxel_size=0.5, downsample=False, deskew=False)
    assert poses.shape == (3, 4, 4)
    # the sensor moved 5 cm a scan along x; the sparse points must recover that
    np.testing.assert_allclose(poses[-1][:3, 3], [0.10, 0.0, 0.0], atol=0.02)


def test_release_that_voxelizes_without_the_hook_is_refused(monkeypatch):
    """Emulate a kiss-icp whose register_frame no longer looks up ``self.voxelize`` on the
    instance (it voxelizes with the class's own code, as the shipped mode does)."""
    from kiss_icp.kiss_icp import KissICP

    original = KissICP.register_frame

    def register_frame(self, frame, timestamps):
        hook = self.__dict__.pop("voxelize", None)
        try:
            return original(self, frame, timestamps)
        finally:
            if hook is not None:
                self.voxelize = hook

    monkeypatch.setattr(KissICP, "register_frame", register_frame)
    with pytest.raises(LidarEnhError, match=r"sampled-points mode did not take on scan 0 "
                                            r"\(register_frame never called"):
        run_kiss_icp(room_scans(), max_range=20.0, voxel_size=0.5, downsample=False)
    # the shipped mode does not depend on the hook and still runs
    assert run_kiss_icp(room_scans(), max_range=20.0, voxel_size=0.5).shape == (3, 4, 4)


def test_release_that_maps_a_subset_is_refused(monkeypatch):
    """Emulate a kiss-icp that calls the hook but maps only part of the frame."""
    from kiss_icp.kiss_icp import KissICP

    original = KissICP.register_frame

    def register_frame(self, frame, timestamps):
        hook = self.voxelize
        self.voxelize = lambda f: (hook(f)[0], f[::2])
        try:
            return original(self, frame, timestamps)
        finally:
            self.voxelize = hook

    monkeypatch.setattr(KissICP, "register_frame", register_frame)
    with pytest.raises(LidarEnhError, match=r"mapped 300 of the 600 points.*kiss-icp>=1.0,<2"):
        run_kiss_icp(room_scans(), max_range=20.0, voxel_size=0.5, downsample=False)
