"""Error against points per frame, one PNG per recording (log axes).

The budget sweep's voxel / random / FPS subsamples draw one curve each; every keypoint row is
a marker at its own points per frame (one colour per model set), and a combination run under
several detector settings (``detectors:`` entries at several ``max_keypoints``, each with its
own ``label``) is joined into its curve; ``voxel`` (KISS-ICP's voxel size) and ``raw`` are
black markers; every point carries its 95 % interval as an error bar.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.odometry.method_scores import safe_name
from lidarenh.odometry.results import KEYPOINT_GROUPS, Scored


def _bar(s: Scored) -> tuple[float, float, float, float]:
    """(x, y, below, above) of a row with ground truth."""
    return (s.row["points_per_frame"], s.ape.value, s.ape.value - s.ape.lo, s.ape.hi - s.ape.value)


def _keypoint_curves(rows: list[Scored]) -> list[np.ndarray]:
    """(x, y) of each method run under several detector settings (e.g. ``detectors:`` entries
    of one detector at several ``max_keypoints``, labelled apart), sorted by points."""
    by_method: dict[str, list[Scored]] = {}
    for s in rows:
        by_method.setdefault(s.row["method"], []).append(s)
    return [np.array(sorted(_bar(s)[:2] for s in runs))
            for runs in by_method.values() if len({s.detector for s in runs}) > 1]


def plot_budgets(label: str, scored: list[Scored], out: Path) -> Path | None:
    """out/<label>_budgets.png, or None when the recording has no ground truth."""
    rows = [s for s in scored if s.ape is not None]
    if not rows:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    sweep: dict[str, list[Scored]] = {}
    for s in rows:
        if s.row["group"] == "sweep":
            sweep.setdefault(s.row["method"], []).append(s)
    for kind, curve in sweep.items():
        pts = np.array(sorted(_bar(s) for s in curve))
        ax.errorbar(pts[:, 0], pts[:, 1], yerr=pts[:, 2:].T, marker="o", ms=3, lw=1.2,
                    capsize=2, label=f"{kind} subsample")
    models = list(dict.fromkeys(s.model for s in rows if s.row["group"] in KEYPOINT_GROUPS))
    colours = plt.cm.tab10(np.linspace(0, 1, max(len(models), 1), endpoint=False))
    for model, colour in zip(models, colours, strict=True):
        mine = [s for s in rows if s.row["group"] in KEYPOINT_GROUPS and s.model == model]
        pts = np.array([_bar(s) for s in mine])
        ax.errorbar(pts[:, 0], pts[:, 1], yerr=pts[:, 2:].T, fmt="^", ms=5, capsize=2,
                    color=colour, label=f"{model} keypoint sets ({len(mine)})")
        for curve in _keypoint_curves(mine):  # one method under several detector settings
            ax.plot(curve[:, 0], curve[:, 1], "-", lw=0.8, color=colour, alpha=0.6)
    for s in rows:
        if s.row["group"] == "baseline":
            x, y, lo, hi = _bar(s)
            ax.errorbar([x], [y], yerr=[[lo], [hi]], fmt="s" if s.row["method"] == "voxel"
                        else "*", ms=7, color="k", capsize=2, label=s.row["method"])
    ax.set_xscale("log")
    ax.set_yscale("log")  # errors span a failed registration (metres) to centimetres
    ax.set_xlabel("points per frame (log)")
    ax.set_ylabel("APE translation RMSE (m, log), 95 % interval")
    ax.set_title(f"{label}: odometry error against point budget")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    path = out / f"{safe_name(label)}_budgets.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path
