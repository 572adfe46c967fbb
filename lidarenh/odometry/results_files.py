"""``results.csv`` and ``results.json``: the downstream judge's results for programs.

``results.csv`` has one row per recording x model set x detector x method x budget x
baseline comparison (docs/evaluation.md, "Results files"); its first columns are
:data:`COLUMNS`, named and ordered so, then :data:`EXTRA_COLUMNS`. Every cell is written with
a fixed number of digits from values computed single-threaded, so the same config on the same
inputs writes the same bytes; ``ms_per_frame`` is measured time and changes run to run, so it
is left empty unless the run asks for timings (``timings: true``).

``results.json`` holds what reproduces and explains the run: the resolved config, package
versions, the git commit of the code, and per row its per-frame point counts and intervals.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
from importlib import metadata
from pathlib import Path

from lidarenh.odometry.results import Comparison, Scored

COLUMNS = [
    "recording", "model", "detector", "method", "budget", "frames", "points_per_frame",
    "percent_of_raw", "ape_rmse_m", "ape_rmse_lo", "ape_rmse_hi", "rpe_trans_rmse_m",
    "seg_trans_pct", "seg_rot_deg_per_m", "baseline", "diff_ape_rmse_m", "diff_lo", "diff_hi",
    "verdict", "ms_per_frame",
]
EXTRA_COLUMNS = [
    "group", "rpe_trans_rmse_lo", "rpe_trans_rmse_hi", "seg_trans_pct_lo", "seg_trans_pct_hi",
    "seg_rot_deg_per_m_lo", "seg_rot_deg_per_m_hi", "seg_lengths_m", "path_m",
    "baseline_points_per_frame", "alignment",
]
PACKAGES = ("lidarenh", "torch", "kiss-icp", "numpy", "numba", "opencv-python-headless",
            "kornia", "onnxruntime", "evo", "rosbags", "ouster-sdk", "lightning")


def budget_cell(row: dict) -> str:
    """``own`` (a keypoint method's own count), ``all`` (raw), ``kiss_voxel`` (voxel at
    KISS-ICP's voxel size), ``match:<method>`` (equal-budget partner) or a sweep entry."""
    if row.get("budget"):
        return row["budget"]
    if row["group"] == "baseline":
        return "all" if row["method"] == "raw" else "kiss_voxel"
    return "own"


def _num(value, digits: int = 6) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return f"{value:.{digits}f}"


def _interval_cells(interval, scale: float = 1.0) -> list[str]:
    if interval is None:
        return ["", "", ""]
    return [_num(interval.value * scale), _num(interval.lo * scale), _num(interval.hi * scale)]


def csv_row(label: str, c: Comparison, timings: bool) -> dict:
    """One results.csv row (every column as text) of comparison `c` on recording `label`."""
    s, row = c.scored, c.scored.row
    ape, rpe = _interval_cells(s.ape), _interval_cells(s.rpe)
    seg_t, seg_r = _interval_cells(s.seg_trans), _interval_cells(s.seg_rot)
    diff = _interval_cells(c.diff)
    series = row.get("series", {})
    ms = row["ms_per_frame_sampling"] + row["ms_per_frame_register"] if timings else None
    cells = {
        "recording": label, "model": s.model, "detector": s.detector, "method": row["method"],
        "budget": budget_cell(row), "frames": str(row["frames"]),
        "points_per_frame": _num(row["points_per_frame"], 1),
        "percent_of_raw": _num(row["percent_of_raw"], 4),
        "ape_rmse_m": ape[0], "ape_rmse_lo": ape[1], "ape_rmse_hi": ape[2],
        "rpe_trans_rmse_m": rpe[0], "seg_trans_pct": seg_t[0], "seg_rot_deg_per_m": seg_r[0],
        "baseline": c.baseline, "diff_ape_rmse_m": diff[0], "diff_lo": diff[1],
        "diff_hi": diff[2], "verdict": c.verdict, "ms_per_frame": _num(ms, 2),
        "group": row["group"], "rpe_trans_rmse_lo": rpe[1], "rpe_trans_rmse_hi": rpe[2],
        "seg_trans_pct_lo": seg_t[1], "seg_trans_pct_hi": seg_t[2],
        "seg_rot_deg_per_m_lo": seg_r[1], "seg_rot_deg_per_m_hi": seg_r[2],
        "seg_lengths_m": " ".join(f"{x:g}" for x in series.get("seg_lengths_m", [])),
        "path_m": _num(series.get("path_m"), 3),
        "baseline_points_per_frame": _num(c.other.row["points_per_frame"], 1) if c.other else "",
        "alignment": row.get("alignment", ""),
    }
    return cells


def write_csv(path: Path, recordings: list[tuple[str, list[Comparison]]], timings: bool) -> None:
    """results.csv: every comparison of every recording, in the run's order."""
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS + EXTRA_COLUMNS, lineterminator="\n")
        writer.writeheader()
        for label, comps in recordings:
            for c in comps:
                writer.writerow(csv_row(label, c, timings))


def git_commit() -> str:
    """The commit of the lidarenh code that ran (``+dirty`` with uncommitted changes), or
    ``unknown`` outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--", "."],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def versions() -> dict[str, str]:
    """Installed versions of the packages that decide the results (absent ones left out)."""
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def _interval_json(interval) -> dict | None:
    return None if interval is None else {"value": interval.value, "lo": interval.lo,
                                          "hi": interval.hi}


def scored_json(s: Scored) -> dict:
    """A row's identity, points per frame (per frame), and its intervals, for results.json."""
    row = s.row
    return {
        "model": s.model, "detector": s.detector, "method": row["method"],
        "group": row["group"], "budget": budget_cell(row), "frames": row["frames"],
        "points_per_frame": row["points_per_frame"], "percent_of_raw": row["percent_of_raw"],
        "points": row.get("series", {}).get("points", []),
        "ape_rmse_m": _interval_json(s.ape), "rpe_trans_rmse_m": _interval_json(s.rpe),
        "seg_trans_pct": _interval_json(s.seg_trans),
        "seg_rot_deg_per_m": _interval_json(s.seg_rot),
        "ms_per_frame": row["ms_per_frame_sampling"] + row["ms_per_frame_register"],
    }


def write_json(path: Path, config: dict, results: list[dict],
               scored: list[list[Scored]], throughput: dict) -> None:
    """results.json: config, versions, commit, per recording its rows and stage throughput."""
    doc = {
        "config": config,
        "versions": versions(),
        "git_commit": git_commit(),
        "recordings": [
            {"recording": res["recording"], "path": res["path"], "frames": res["frames"],
             "notes": [n for n in res["notes"]], "rows": [scored_json(s) for s in rows],
             "scans_per_second": throughput.get(res["recording"], {})}
            for res, rows in zip(results, scored, strict=True)
        ],
    }
    path.write_text(json.dumps(doc, indent=1))
