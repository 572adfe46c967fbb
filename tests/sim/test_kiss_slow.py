"""KISS-ICP on simulated sequences: the hall is easy, the degenerate corridor is not (slow)."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.io.sources import open_recording
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.sim import simulate_sequence


def _ape_rmse(estimate: np.ndarray, reference: np.ndarray) -> float:
    """APE translation RMSE after SE(3) Umeyama alignment of positions (N, 3)."""
    from evo.core.geometry import umeyama_alignment

    rot, trans, _ = umeyama_alignment(estimate.T, reference.T, with_scale=False)
    aligned = estimate @ rot.T + trans
    return float(np.sqrt(np.mean(np.sum((aligned - reference) ** 2, axis=1))))


def _kiss_error(tmp_path, scene: str, scans: int) -> tuple[float, float]:
    rec = open_recording(simulate_sequence(scene, scans, out=tmp_path / scene))
    clouds = []
    for frame in rec:
        t = frame.timestamps[frame.geometry.measurement_columns()]
        clouds.append((frame.xyz[frame.valid].astype(np.float64), t[frame.valid]))
    poses = run_kiss_icp(clouds, max_range=50.0)
    gt = rec.ground_truth.positions
    travelled = float(np.sum(np.linalg.norm(np.diff(gt, axis=0), axis=1)))
    return _ape_rmse(poses[:, :3, 3], gt), travelled


@pytest.mark.slow
def test_kiss_icp_tracks_the_hall_but_not_the_corridor(tmp_path):
    hall, hall_path = _kiss_error(tmp_path, "hall", 60)
    corridor, corridor_path = _kiss_error(tmp_path, "corridor", 60)
    assert hall_path > 4.0 and corridor_path > 2.0
    assert hall < 0.02 * hall_path  # a few cm over metres
    assert corridor > 0.1 * corridor_path  # motion along the axis is unobservable
    assert corridor / corridor_path > 10 * hall / hall_path
