"""Tables (Markdown + CSV, the paper's layout), plots and the leaderboard of an odometry run.

Paper layout: one row per method (comb_0..comb_6, then the baselines and the prior work's
k_j), one column per recording. The error table's cells read
``(APE trans mean/rmse m, APE rot mean deg)``; the points table gives points per frame.
Extra tables the paper lacks: RPE, percent of raw points, time per frame, repeatability.
With several detectors (lidarenh.odometry.detectors) every row but the baselines' carries its
detector: ``native [aliked]/comb_0``, ``4_7 [aliked]``, and so does the leaderboard.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from lidarenh.odometry.method_scores import safe_name
from lidarenh.sampling.combos import IMAGE_KINDS

GROUP_ORDER = {"combo": 0, "baseline": 1, "prior": 2}


def _row_key(row: dict, many_models: bool) -> str:
    if row["group"] == "combo" and many_models:
        return f"{row['model']}/{row['method']}"
    if row.get("detector"):  # a prior-work row of one of several detectors
        return f"{row['method']} [{row['detector']}]"
    return row["method"]


def _fmt(value, digits=3) -> str:
    return (
        "-"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else (f"{value:.{digits}f}")
    )


def pivot(rows: list[dict], cell) -> tuple[list[str], list[str], dict]:
    """(method keys, recordings, {(key, recording): text}) in the paper's row order."""
    many = len({r["model"] for r in rows if r["group"] == "combo"}) > 1
    recordings = list(dict.fromkeys(r["recording"] for r in rows))
    ordered = sorted(rows, key=lambda r: (GROUP_ORDER[r["group"]], r["model"], r["method"]))
    keys = list(dict.fromkeys(_row_key(r, many) for r in ordered))
    cells = {(_row_key(r, many), r["recording"]): cell(r) for r in rows}
    return keys, recordings, cells


def error_cell(row: dict) -> str:
    if "ape_trans_mean" not in row:
        return "no gt"
    return (
        f"({_fmt(row['ape_trans_mean'])}/{_fmt(row['ape_trans_rmse'])}, "
        f"{_fmt(row['ape_rot_mean'])})"
    )


TABLES = {
    "errors": ("Translation error (mean/rmse, m), rotation error (mean, deg)", error_cell),
    "points": ("Number of points per frame", lambda r: f"{r['points_per_frame']:.0f}"),
    "percent_of_raw": ("Points per frame, percent of raw", lambda r: f"{r['percent_of_raw']:.2f}"),
    "rpe": (
        "RPE per frame (trans rmse m, rot rmse deg)",
        lambda r: (
            "no gt"
            if "rpe_trans_rmse" not in r
            else f"({_fmt(r['rpe_trans_rmse'])}, {_fmt(r['rpe_rot_rmse'])})"
        ),
    ),
    "time": (
        "ms per frame (making its images + detecting and matching on them + registration)",
        lambda r: f"{r['ms_per_frame_sampling'] + r['ms_per_frame_register']:.1f}",
    ),
}


def write_grid(
    out: Path,
    name: str,
    title: str,
    corner: str,
    columns: list[str],
    rows: list[tuple[str, list]],
    md_cell,
    csv_cell,
    footer: list[str] | None = None,
    csv_corner: str | None = None,
) -> str:
    """Write a key x column grid as out/<name>.md (bold title, pipe table, footer) and .csv.

    Args:
        rows: (row key, one value per column); `md_cell` / `csv_cell` turn a value into the
            Markdown / CSV cell.
        csv_corner: header of the CSV key column when it differs from the Markdown `corner`.

    Returns:
        The Markdown text.
    """
    lines = [
        f"**{title}**",
        "",
        f"| {corner} | " + " | ".join(columns) + " |",
        "|---|" + "---|" * len(columns),
    ]
    lines += [f"| {key} | " + " | ".join(md_cell(v) for v in values) + " |" for key, values in rows]
    lines += footer or []
    text = "\n".join(lines) + "\n"
    (out / f"{name}.md").write_text(text)
    with open(out / f"{name}.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow([csv_corner or corner, *columns])
        for key, values in rows:
            writer.writerow([key, *(csv_cell(v) for v in values)])
    return text


def write_table(rows: list[dict], name: str, out: Path) -> str:
    """Write table `name` (see TABLES) as out/<name>.md and .csv; returns the Markdown."""
    title, cell = TABLES[name]
    keys, recordings, cells = pivot(rows, cell)
    grid = [(key, [cells.get((key, r)) for r in recordings]) for key in keys]
    footer = []
    if name in ("errors", "rpe"):
        how = {r["recording"]: r["alignment"] for r in rows if "alignment" in r}
        if how:
            footer = [
                "",
                "Alignment to ground truth (evo): "
                + ", ".join(
                    f"{rec} {'SE(3)' if a == 'se3' else 'first pose (path too straight/short)'}"
                    for rec, a in how.items()
                ),
            ]
    return write_grid(
        out, name, title, "Combination", recordings, grid,
        md_cell=lambda v: "-" if v is None else v,
        csv_cell=lambda v: "" if v is None else v,
        footer=footer,
        csv_corner="method",
    )


def write_repeatability(results: list[dict], out: Path) -> str:
    """Repeatability (3 px) per model/image kind x recording, Markdown + CSV."""
    recordings = [r["recording"] for r in results]
    keys = list(dict.fromkeys(k for r in results for k in r["repeatability"]))
    grid = [(key, [r["repeatability"].get(key) for r in results]) for key in keys]
    return write_grid(
        out, "repeatability",
        "3 px repeatability (detector on each image kind, consecutive frames)",
        "model/image", recordings, grid,
        md_cell=_fmt,
        csv_cell=lambda v: "" if v is None else f"{v:.4f}",
    )


NATIVE = "native images (no model)"


def _native(model: str) -> str:
    """The leaderboard's name for native-only rows of `model` ("native [orb]": per detector)."""
    detector = model[model.rindex(" ["):] if model.endswith("]") and " [" in model else ""
    return NATIVE + detector


def _enhanced(kinds) -> bool:
    """Whether any of these image kinds comes from an SR or colorization model."""
    return any(IMAGE_KINDS[k][1] or IMAGE_KINDS[k][2] for k in kinds if k in IMAGE_KINDS)


def leaderboard(results: list[dict], out: Path) -> str:
    """Rank model sets by their best combination's APE rmse relative to the voxel baseline.

    A model set is scored on the combinations that use its models; combinations of native
    images only (run once, whatever the model sets) form their own row, ``native images (no
    model)``, so that a model set is not credited with, or blamed for, images it did not make.

    Recordings differ in scale (a 3-scan mocap room against kilometres of road), so a plain
    mean of rmse in metres is decided by the largest recording. Each recording's best-combo
    rmse is divided by the voxel baseline's rmse on the same recording (raw's when voxel was
    not run); the geometric mean of these ratios over recordings ranks the model sets
    (< 1: keypoint sampling beats the voxel baseline). Metres are shown beside it.
    """
    by_model: dict[str, list[float]] = {}
    ratios: dict[str, list[float]] = {}
    mean_combo: dict[str, list[float]] = {}
    for res in results:
        best: dict[str, float] = {}
        reference = {}
        for row in res["rows"]:
            if "ape_trans_rmse" not in row:
                continue
            if row["group"] == "baseline":
                reference[row["method"]] = row["ape_trans_rmse"]
            elif row["group"] == "combo":
                model = row["model"]
                model = model if _enhanced(row.get("points_per_kind", {})) else _native(model)
                best[model] = min(best.get(model, math.inf), row["ape_trans_rmse"])
                mean_combo.setdefault(model, []).append(row["ape_trans_rmse"])
        ref = reference.get("voxel", reference.get("raw"))
        for model, value in best.items():
            by_model.setdefault(model, []).append(value)
            if ref:
                ratios.setdefault(model, []).append(value / ref)

    def score(model: str) -> float:
        r = ratios.get(model)
        return float(np.exp(np.mean(np.log(np.maximum(r, 1e-12))))) if r else math.inf

    rep: dict[str, list[float]] = {}
    for res in results:
        for key, value in res["repeatability"].items():
            model, _, kind = key.partition("/")
            rep.setdefault(model if _enhanced([kind]) else _native(model), []).append(value)
    ranked = sorted(by_model, key=lambda m: (score(m), np.mean(by_model[m])))
    lines = [
        "**Leaderboard of model sets** (lower is better; each is scored on the combinations "
        "that use its models)",
        "",
        "| rank | model set | best-combo rmse / baseline rmse (geometric mean over "
        "recordings) | best-combo APE rmse (m, mean) | all-combo APE rmse (m, mean) | "
        "repeatability of its images |",
        "|---|---|---|---|---|---|",
    ]
    for i, model in enumerate(ranked, 1):
        lines.append(
            f"| {i} | {model} | {_fmt(score(model) if model in ratios else None)} | "
            f"{np.mean(by_model[model]):.3f} | {np.mean(mean_combo[model]):.3f} | "
            f"{_fmt(float(np.nanmean(rep[model])) if model in rep else None)} |"
        )
    if not ranked:
        lines.append("| - | no recording with ground truth | - | - | - | - |")
    text = "\n".join(lines) + "\n"
    (out / "leaderboard.md").write_text(text)
    return text


def plot_recording(result: dict, out: Path) -> list[Path]:
    """XY trajectory (ground truth vs methods) and APE-over-time PNGs of one recording."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot, label = result["plot"], result["recording"]
    paths = []
    fig, ax = plt.subplots(figsize=(7, 6))
    if plot["gt"] is not None:
        gt = np.asarray(plot["gt"])
        ax.plot(gt[:, 0], gt[:, 1], "k-", lw=2.5, label="ground truth")
    for name, xyz in plot["methods"].items():
        p = np.asarray(xyz)
        ax.plot(p[:, 0], p[:, 1], lw=1, label=name)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    names = {"se3": "SE(3)-aligned", "origin": "first poses aligned"}
    how = ", ".join(names[a] for a in plot.get("alignment", []))
    ax.set_title(f"{label}: trajectories" + (f" ({how})" if how else ""))
    ax.legend(fontsize=6, ncol=2)
    paths.append(out / f"{safe_name(label)}_trajectory.png")
    fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)
    if plot["errors"]:
        fig, ax = plt.subplots(figsize=(8, 4))
        t = np.asarray(plot["stamps_s"])
        for name, err in plot["errors"].items():
            ax.plot(t[: len(err)], err, lw=1, label=name)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("APE translation (m)")
        ax.set_title(f"{label}: error over time")
        ax.legend(fontsize=6, ncol=2)
        paths.append(out / f"{safe_name(label)}_error.png")
        fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
        plt.close(fig)
    return paths
