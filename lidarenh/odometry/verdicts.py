"""The judge's tables for people: every trajectory with its intervals, and verdicts with ties.

``judged.md``: per recording, each row's points, APE / RPE RMSE and segment errors with their
95 % block-bootstrap intervals, and each keypoint row's paired verdict against raw, voxel and
its equal-budget partners. ``leaderboard.md`` starts with one ranking per recording: each
model set's best combination by APE RMSE, with verdicts against voxel and its equal-budget
FPS partner, and against the model set ranked just above it; model sets the paired interval
cannot tell apart share a rank ("tie").
"""

from __future__ import annotations

from lidarenh.odometry.bootstrap import BootstrapSettings, paired, verdict
from lidarenh.odometry.results import Comparison, Scored, too_short
from lidarenh.odometry.segments import describe_lengths

JUDGED = ("raw", "voxel", "voxel_eq", "random_eq", "fps_eq")


def _ci(interval, digits: int = 3) -> str:
    if interval is None:
        return "no gt"
    return f"{interval.value:.{digits}f} [{interval.lo:.{digits}f}, {interval.hi:.{digits}f}]"


def _verdict(c: Comparison | None) -> str:
    if c is None or c.diff is None:
        return "-"
    d = c.diff
    return f"{c.verdict} ({d.value:+.3f} [{d.lo:+.3f}, {d.hi:+.3f}])"


def _name(s: Scored) -> str:
    row = s.row
    if row["group"] == "sweep":
        return f"{row['method']} @{row['budget']}"
    if row["group"] == "equal_budget":
        return f"{s.model}/{row['budget'][len('match:'):]} {row['method']}_eq"
    if row["group"] == "baseline":
        return row["method"]
    return f"{s.model}/{row['method']}" + (f" [{s.detector}]" if s.detector else "")


def judged_table(label: str, comps: list[Comparison], frames: int,
                 settings: BootstrapSettings) -> str:
    """The Markdown section of one recording in judged.md."""
    level, short = settings.level, too_short([c.scored for c in comps], settings)
    by_row: dict[int, dict[str, Comparison]] = {}
    rows: list[Scored] = []
    for c in comps:
        if id(c.scored) not in by_row:
            by_row[id(c.scored)] = {}
            rows.append(c.scored)
        by_row[id(c.scored)][c.baseline] = c
    series = next((s.row["series"] for s in rows if "seg_lengths_m" in s.row["series"]), {})
    lengths = describe_lengths(tuple(series.get("seg_lengths_m", ())))
    head = (f"**{label}** ({frames} frames; {100 * level:.0f} % block-bootstrap intervals; "
            f"segments {lengths} of the {series.get('path_m', float('nan')):.1f} m path; "
            "verdict = method minus baseline APE RMSE, m)"
            + (f"; {short}: every verdict is a tie" if short else ""))
    lines = [head, "", "| method | points/frame | APE rmse (m) | RPE rmse (m) | segment % | "
             "segment deg/m | " + " | ".join(f"vs {b}" for b in JUDGED) + " |",
             "|---|---|---|---|---|---|" + "---|" * len(JUDGED)]
    for s in rows:
        mine = by_row[id(s)]
        lines.append(
            f"| {_name(s)} | {s.row['points_per_frame']:.0f} | {_ci(s.ape)} | {_ci(s.rpe)} | "
            f"{_ci(s.seg_trans, 2)} | {_ci(s.seg_rot, 4)} | "
            + " | ".join(_verdict(mine.get(b)) for b in JUDGED) + " |"
        )
    return "\n".join(lines) + "\n"


def _best_per_model(scored: list[Scored]) -> list[Scored]:
    """Each (model set, detector)'s combination of least APE RMSE, best first."""
    best: dict[tuple[str, str], Scored] = {}
    for s in scored:
        if s.row["group"] != "combo" or s.ape is None:
            continue
        key = (s.model, s.detector)
        if key not in best or s.ape.value < best[key].ape.value:
            best[key] = s
    return sorted(best.values(), key=lambda s: s.ape.value)


def ranking(label: str, scored: list[Scored], comps: list[Comparison],
            settings: BootstrapSettings) -> str:
    """One recording's tie-aware ranking of model sets by their best combination (none on a
    recording too short to rank)."""
    ranked, short = _best_per_model(scored), too_short(scored, settings)
    if short:
        return f"**{label}**: {short}; its rows are in judged.md, none is ranked.\n"
    lines = [f"**{label}**", "", "| rank | model set / best combination | points/frame | "
             "APE rmse (m) | vs the one above | vs voxel | vs fps_eq |",
             "|---|---|---|---|---|---|---|"]
    if not ranked:
        return "\n".join(lines + ["| - | no combination with ground truth | - | - | - | - | - |"])
    found = {(id(c.scored), c.baseline): c for c in comps}
    rank = 1
    for i, s in enumerate(ranked):
        above = "-"
        if i:
            diff = paired(s.ape, ranked[i - 1].ape, settings.level)
            v = verdict(diff)
            rank = rank if v == "tie" else i + 1
            above = f"{v} ({diff.value:+.3f} [{diff.lo:+.3f}, {diff.hi:+.3f}])"
        lines.append(
            f"| {rank} | {_name(s)} | {s.row['points_per_frame']:.0f} | {_ci(s.ape)} | {above} | "
            f"{_verdict(found.get((id(s), 'voxel')))} | {_verdict(found.get((id(s), 'fps_eq')))} |"
        )
    return "\n".join(lines) + "\n"


def write_verdicts(out, recordings: list[tuple[str, int, list[Scored], list[Comparison]]],
                   settings: BootstrapSettings, summary: str) -> str:
    """judged.md and leaderboard.md (per-recording rankings, then `summary`); returns the
    leaderboard's text."""
    judged = [judged_table(label, comps, frames, settings)
              for label, frames, _, comps in recordings]
    (out / "judged.md").write_text("\n".join(judged))
    board = ["**Leaderboard per recording** (ties: the paired interval of the APE RMSE "
             "difference includes 0; the best combination is chosen on the same frames it is "
             "scored on, so its lead is optimistic)", ""]
    board += [ranking(label, scored, comps, settings) for label, _, scored, comps in recordings]
    text = "\n".join(board) + "\n" + summary
    (out / "leaderboard.md").write_text(text)
    return text
