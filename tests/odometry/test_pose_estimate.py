"""KISS-ICP's trajectory of a simulated recording as the pose source of frame pairs, where the
recording's ground truth is not used: its consecutive relative poses are near the truth and its
pairs' correspondences nearly those of the ground truth."""

from __future__ import annotations

import numpy as np

from lidarenh.data.correspondence import pixel_correspondence
from lidarenh.data.frame_pairs import recording_poses
from lidarenh.data.store import PreparedStore, prepare_store
from lidarenh.io.trajectory import read_trajectory
from lidarenh.odometry.pose_estimate import estimate_trajectory
from lidarenh.sim import simulate_sequence


def test_kiss_estimate_poses_frame_pairs(tmp_path):
    bag = simulate_sequence("hall", 4, sensor="os0-64", columns=512, out=tmp_path / "hall",
                            workers=1, seed=2)
    tum = estimate_trajectory(bag, tmp_path / "hall.kiss.tum")
    assert len(read_trajectory(tum)) == 4
    stored = PreparedStore(prepare_store([bag], tmp_path / "store", progress=False)).recordings[0]
    truth, _ = recording_poses(stored)
    kiss, where = recording_poses(stored, tum)
    assert "hall.kiss.tum" in where
    store = PreparedStore(tmp_path / "store")
    for i in range(3):
        rel_true = np.linalg.inv(truth[i]) @ truth[i + 1]
        rel_kiss = np.linalg.inv(kiss[i]) @ kiss[i + 1]
        # within 0.1 m: at 10 m a fifth of a 512-column pixel (0.7 deg)
        assert np.linalg.norm(rel_kiss[:3, 3] - rel_true[:3, 3]) < 0.1
        a, b = (np.array(store.image(r, "range")) for r in store.scans()[i : i + 2])
        _, ok_true = pixel_correspondence(a, b, stored.sensor, rel_true)
        _, ok_kiss = pixel_correspondence(a, b, stored.sensor, rel_kiss)
        assert ok_kiss.sum() > 0.9 * ok_true.sum()
