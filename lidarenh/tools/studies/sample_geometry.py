"""Why keypoint-sampled clouds register worse than subsamples of the same size: their geometry.

For each scan written by ``lidarenh sample --format npz`` it compares the keypoint sample with
the farthest-point and random subsamples of the same scan at the same number of points
(lidarenh.odometry.budgets.BudgetSampler, as the judge's equal-budget partners draw them):

* **coverage**: median and 90th percentile distance (m) from every return of the scan to the
  nearest sampled point (how much of the scene the sample leaves without a point near it);
* **occupied voxels**: 1 m voxels holding at least one sampled point;
* **weakest direction**: the smallest eigenvalue of the mean of n n^T over the sampled points,
  n the surface normal there (PCA of the scan's 12 nearest returns): how well the sample pins
  the translation along its least constrained direction for point-to-plane ICP (1/3 for
  normals spread evenly, 0 when every normal is perpendicular to one direction, as on a long
  featureless corridor wall).

    python eval/studies/sample_geometry.py RECORDING?scans=A-B SAMPLED_NPZ_FOLDER [...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from lidarenh.io.clouds.files import cloud_xyz
from lidarenh.io.sources import open_recording
from lidarenh.odometry.budgets import BudgetSampler
from lidarenh.odometry.equal_budget import window_points
from lidarenh.odometry.settings import OdometrySettings

NEIGHBOURS = 12
VOXEL_M = 1.0
WINDOW = OdometrySettings(max_range=100.0)  # the judge's KISS-ICP range window (its configs')


def kept_xyz(path: Path) -> np.ndarray:
    """(N, 3) float64 x, y, z of the points `lidarenh sample` kept in one .npz scan."""
    return cloud_xyz(np.load(path)["points"], path)


def normals(xyz: np.ndarray, tree: cKDTree, at: np.ndarray) -> np.ndarray:
    """(K, 3) unit surface normals at points `at` (K, 3): the least-variance direction of each
    point's NEIGHBOURS nearest returns of the scan."""
    _, idx = tree.query(at, k=NEIGHBOURS)
    patches = xyz[idx] - xyz[idx].mean(axis=1, keepdims=True)  # (K, NEIGHBOURS, 3)
    _, vectors = np.linalg.eigh(np.einsum("kni,knj->kij", patches, patches))
    return vectors[:, :, 0]


def geometry(xyz: np.ndarray, tree: cKDTree, sample: np.ndarray) -> dict[str, float]:
    """Coverage, occupied voxels and the weakest direction of (K, 3) points `sample`."""
    dist, _ = cKDTree(sample).query(xyz)
    n = normals(xyz, tree, sample)
    weakest = float(np.linalg.eigvalsh(n.T @ n / len(n))[0])
    voxels = len(np.unique(np.floor(sample / VOXEL_M).astype(np.int64), axis=0))
    return {"median_m": float(np.median(dist)), "p90_m": float(np.percentile(dist, 90)),
            "voxels": float(voxels), "weakest": weakest}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", help="the recording the samples were drawn from")
    parser.add_argument("sampled", nargs="+", type=Path, help="npz folders of lidarenh sample")
    args = parser.parse_args(argv)
    rec = open_recording(args.recording)
    frames = [rec[i] for i in range(len(rec))]
    print("| sample | points | coverage median (m) | coverage p90 (m) | 1 m voxels | weakest "
          "direction |")
    print("|---|---|---|---|---|---|")
    for folder in args.sampled:
        rows: dict[str, list[dict]] = {"keypoints": [], "fps": [], "random": []}
        files = sorted(folder.glob("*.npz"))
        if len(files) != len(frames):
            raise SystemExit(f"{folder}: expected {len(frames)} scans, found {len(files)}")
        for i, (frame, file) in enumerate(zip(frames, files, strict=True)):
            kept = kept_xyz(file)
            xyz, _ = window_points(frame, WINDOW)  # the returns the judge's partners draw from
            tree, budget = cKDTree(xyz), BudgetSampler(xyz, frame=i)
            rows["keypoints"].append(geometry(xyz, tree, kept))
            for kind in ("fps", "random"):
                rows[kind].append(geometry(xyz, tree, xyz[budget.sample(kind, len(kept))]))
        points = np.mean([len(kept_xyz(f)) for f in files])
        for kind, values in rows.items():
            mean = {k: np.mean([v[k] for v in values]) for k in values[0]}
            print(f"| {folder.name} {kind} | {points:.0f} | {mean['median_m']:.3f} | "
                  f"{mean['p90_m']:.3f} | {mean['voxels']:.0f} | {mean['weakest']:.3f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
