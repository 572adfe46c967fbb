"""Everything a run writes once its recordings are scored: intervals, verdicts, files, plots.

The recipe: each recording's rows get their bootstrap intervals and paired comparisons
(lidarenh.odometry.results), then the files for programs (results.csv / results.json), the
tables for people (the paper's tables, judged.md, leaderboard.md) and the plots.
"""

from __future__ import annotations

import json
from pathlib import Path

from lidarenh.odometry.bootstrap import BootstrapSettings
from lidarenh.odometry.budget_plot import plot_budgets
from lidarenh.odometry.report import TABLES, leaderboard, plot_recording, write_repeatability
from lidarenh.odometry.report import write_table as _write_table
from lidarenh.odometry.results import comparisons, score_recording
from lidarenh.odometry.results_files import write_csv, write_json
from lidarenh.odometry.verdicts import write_verdicts

PAPER_GROUPS = ("combo", "baseline", "prior")  # rows of the paper's tables


def throughput(result: dict) -> dict[str, float]:
    """Scans per second of each stage of one recording (all model sets and methods)."""
    frames = max(result["frames"], 1)
    seconds = dict(result["stage_seconds"])
    rows = result["rows"]
    seconds["register"] = sum(r["ms_per_frame_register"] * r["frames"] for r in rows) / 1e3
    seconds["equal_budget"] = sum(r["ms_per_frame_sampling"] * r["frames"] for r in rows
                                  if r["group"] in ("equal_budget", "sweep")) / 1e3
    return {stage: (frames / sec if sec > 0 else float("inf")) for stage, sec in seconds.items()}


def write_results(results: list[dict], out_dir: Path, config: dict) -> dict:
    """Every file of a results folder from its recordings' results; prints the tables."""
    settings = BootstrapSettings(**(config.get("bootstrap") or {}))
    detector = (config.get("sampling") or {}).get("detector", "")
    scored = [score_recording(res["rows"], settings, detector) for res in results]
    comps = [comparisons(s, settings) for s in scored]
    labels = [res["recording"] for res in results]
    write_csv(out_dir / "results.csv", list(zip(labels, comps, strict=True)),
              bool(config.get("timings")))
    speeds = {res["recording"]: throughput(res) for res in results}
    write_json(out_dir / "results.json", config, results, scored, speeds)
    rows = [row for res in results for row in res["rows"]]
    notes = [note for res in results for note in res["notes"]]
    _write_metrics(out_dir, results, rows, notes)
    paper_rows = [r for r in rows if r["group"] in PAPER_GROUPS]
    texts = [_write_table(paper_rows, name, out_dir) for name in TABLES]
    texts.append(write_repeatability(results, out_dir))
    summary = leaderboard(results, out_dir)
    texts.append(write_verdicts(out_dir, [
        (label, res["frames"], s, c)
        for label, res, s, c in zip(labels, results, scored, comps, strict=True)
    ], settings, "**Across recordings**\n\n" + summary))
    for res, s in zip(results, scored, strict=True):
        plot_recording(res, out_dir)
        plot_budgets(res["recording"], s, out_dir)
    print("\n".join(texts))
    for label, speed in speeds.items():
        print(f"{label}: scans/s " + ", ".join(f"{k} {v:.1f}" for k, v in speed.items()))
    if notes:
        print("Notes:\n" + "\n".join(f"- {n}" for n in notes))
    return {"rows": rows, "notes": notes, "out": str(out_dir)}


def _write_metrics(out_dir: Path, results: list[dict], rows: list[dict], notes: list[str]):
    """metrics.json: every row (without its per-frame series), notes, per-recording facts."""
    keys = ("recording", "path", "frames", "channels", "repeatability", "stage_seconds")
    metrics = {
        "rows": [{k: v for k, v in row.items() if k != "series"} for row in rows],
        "notes": notes,
        "recordings": [{k: res[k] for k in keys} for res in results],
    }
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=1))
