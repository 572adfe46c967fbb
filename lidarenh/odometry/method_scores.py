"""Each method's trajectory scored: one table row (points, time, evo errors) and plot data.

Rows hold points per frame against the raw cloud, sampling and registration milliseconds per
frame, points per image kind and, with ground truth, evo's APE/RPE after alignment
(lidarenh.odometry.metrics); the plot data holds XY positions and per-frame APE per method.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.io.trajectory import Trajectory, write_kitti, write_tum
from lidarenh.odometry.metrics import error_series
from lidarenh.odometry.registration import Registered
from lidarenh.odometry.segments import segment_errors


def safe_name(name: str) -> str:
    """A file-name-safe version of a label."""
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "_"


def write_trajectories(folder: Path, stamps_ns: list[int], results: list[Registered]) -> None:
    """``folder/<model>/<method>.tum`` and ``.kitti`` of every registered method."""
    for res in results:
        run = res.run
        model_dir = folder / safe_name(run.model)
        model_dir.mkdir(parents=True, exist_ok=True)
        traj = Trajectory(
            np.asarray(stamps_ns, np.int64), res.poses, frame=f"{run.model}/{run.method}"
        )
        write_tum(traj, model_dir / f"{run.method}.tum")
        write_kitti(traj, model_dir / f"{run.method}.kitti")


def method_row(label: str, res: Registered, raw_points: list[int]) -> dict:
    """The table row of one method without its errors: points, percent of raw, ms per frame."""
    run, frames = res.run, max(len(res.poses), 1)
    raw_mean = float(np.mean(raw_points))
    return {
        "recording": label,
        "model": run.model,
        "method": run.method,
        "group": run.group,
        "frames": len(res.poses),
        "points_per_frame": float(np.mean(run.points)),
        "raw_points_per_frame": raw_mean,
        "percent_of_raw": 100.0 * float(np.mean(run.points)) / max(raw_mean, 1.0),
        "ms_per_frame_sampling": 1e3 * run.seconds / frames,
        "ms_per_frame_register": 1e3 * res.seconds_per_frame,
        "points_per_kind": {k: v / frames for k, v in run.counts.items()},
        "budget": run.budget,
        "series": {"points": [int(p) for p in run.points]},
    }


def score_methods(
    label: str,
    results: list[Registered],
    stamps_ns: list[int],
    raw_points: list[int],
    gt_rel: np.ndarray | None,
    model_sets: int,
) -> tuple[list[dict], dict]:
    """(rows, plot) of a recording's methods; errors against `gt_rel` (N, 4, 4) when given.

    Each row's ``series`` holds what its statistics are means of, for the bootstrap
    (lidarenh.odometry.bootstrap): points per frame and, with ground truth, the per-frame APE,
    per-pair RPE and per-start-frame segment errors (:func:`error_lists`).

    Plot data: ``gt`` and ``methods`` XY(Z) positions (m), ``errors`` per-frame APE (m),
    ``stamps_s`` from the first scan and ``alignment`` (evo's kinds used). Combinations are
    keyed ``model/method`` when `model_sets` > 1.
    """
    plot = {
        "gt": None if gt_rel is None else gt_rel[:, :3, 3].tolist(),
        "methods": {},
        "errors": {},
        "stamps_s": [(s - stamps_ns[0]) * 1e-9 for s in stamps_ns],
    }
    rows = []
    for res in results:
        run, row = res.run, method_row(label, res, raw_points)
        key = run.method if run.group != "combo" or model_sets == 1 else f"{run.model}/{run.method}"
        drawn = run.group not in ("equal_budget", "sweep")  # partners: in the budget plots
        if gt_rel is not None:
            errors, aligned, series = error_series(res.poses, gt_rel, plot["stamps_s"])
            row.update(errors.to_dict())
            row["series"].update(error_lists(series, segment_errors(res.poses, gt_rel)))
            plot["alignment"] = sorted(set(plot.get("alignment", [])) | {errors.alignment})
            if drawn:
                plot["methods"][key] = aligned[:, :3, 3].tolist()
                plot["errors"][key] = series["ape"].tolist()
        elif drawn:
            plot["methods"][key] = res.poses[:, :3, 3].tolist()
        rows.append(row)
    return rows, plot


def error_lists(series: dict, segments) -> dict:
    """Plain lists of a trajectory's per-unit errors (JSON-ready, exact floats): ``ape``,
    ``rpe`` and the segments' per-start sums ``seg_trans`` / ``seg_rot`` and counts
    ``seg_count``, with ``seg_lengths_m`` and ``path_m``."""
    return {
        "ape": series["ape"].tolist(),
        "rpe": series["rpe"].tolist(),
        "rpe_rot": series["rpe_rot"].tolist(),
        "seg_trans": segments.trans_sum.tolist(),
        "seg_rot": segments.rot_sum.tolist(),
        "seg_count": segments.count.tolist(),
        "seg_lengths_m": list(segments.lengths_m),
        "path_m": segments.path_m,
    }
