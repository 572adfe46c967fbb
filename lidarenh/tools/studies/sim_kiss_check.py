"""KISS-ICP as shipped on simulated sequences: is the ground truth usable, is the corridor hard?

Simulates `--scans` scans of each scene (ROS2 ouster-ros bag in a temporary folder), reads them
back with ``open_recording``, runs KISS-ICP on all points with per-point timestamps (its own
voxelization and deskewing), aligns the estimate to the ground truth (Umeyama SE(3), no scale,
positions) and prints APE translation RMSE against the distance travelled.

    nice -n 10 python eval/studies/sim_kiss_check.py --scans 100 --scenes hall corridor
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from lidarenh.io.sources import open_recording
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.sim import simulate_sequence


def umeyama_rmse(estimate: np.ndarray, reference: np.ndarray) -> float:
    """APE translation RMSE (m) of positions (N, 3) after the best rigid alignment."""
    mu_e, mu_r = estimate.mean(0), reference.mean(0)
    cov = (reference - mu_r).T @ (estimate - mu_e) / len(estimate)
    u, _, vt = np.linalg.svd(cov)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1.0
    rot = u @ s @ vt
    aligned = (estimate - mu_e) @ rot.T + mu_r
    return float(np.sqrt(np.mean(np.sum((aligned - reference) ** 2, axis=1))))


def scans_of(rec):
    """(xyz (N, 3), per-point seconds (N,)) of every frame's returns."""
    for frame in rec:
        valid = frame.valid
        t = frame.timestamps[frame.geometry.measurement_columns()]
        yield frame.xyz[valid].astype(np.float64), t[valid]


def check(scene: str, scans: int, folder: Path, max_ranges: list[float]) -> list[dict]:
    t0 = time.perf_counter()
    out = simulate_sequence(scene, scans, out=folder / scene, seed=0)
    sim_s = time.perf_counter() - t0
    rec = open_recording(out)
    gt = rec.ground_truth.positions
    travelled = float(np.sum(np.linalg.norm(np.diff(gt, axis=0), axis=1)))
    rows = []
    for max_range in max_ranges:
        t0 = time.perf_counter()
        poses = run_kiss_icp(scans_of(rec), max_range=max_range)
        rmse = umeyama_rmse(poses[:, :3, 3], gt)
        rows.append(
            {
                "scene": scene,
                "scans": scans,
                "max_range": max_range,
                "voxel": max_range / 100,
                "travelled_m": travelled,
                "ape_rmse_m": rmse,
                "relative": rmse / travelled,
                "kiss_s": time.perf_counter() - t0,
                "sim_s": sim_s,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scans", type=int, default=100)
    parser.add_argument("--scenes", nargs="+", default=["hall", "corridor"])
    parser.add_argument(
        "--max-range",
        type=float,
        nargs="+",
        default=[100.0, 50.0],
        help="KISS-ICP max_range values (voxel = max_range / 100); 100 = shipped",
    )
    args = parser.parse_args(argv)
    print(
        f"{'scene':10s} {'scans':>5s} {'max_r':>6s} {'voxel':>6s} {'travel m':>9s} "
        f"{'APE rmse m':>10s} {'rel %':>6s} {'kiss s':>7s}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for scene in args.scenes:
            for r in check(scene, args.scans, Path(tmp), args.max_range):
                print(
                    f"{r['scene']:10s} {r['scans']:5d} {r['max_range']:6.0f} {r['voxel']:6.2f} "
                    f"{r['travelled_m']:9.2f} {r['ape_rmse_m']:10.3f} "
                    f"{100 * r['relative']:6.2f} {r['kiss_s']:7.1f}",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
