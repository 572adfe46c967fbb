"""Every scored trajectory with its intervals, and its paired comparisons with its baselines.

:func:`score_recording` turns one recording's rows (each with its per-unit ``series``, see
lidarenh.odometry.method_scores) into :class:`Scored` rows: APE, RPE and segment errors with
block-bootstrap intervals (lidarenh.odometry.bootstrap), all drawn from one set of frame draws
per recording. :func:`comparisons` pairs each row with what it is judged against:

- a keypoint row (combination or prior work): ``raw`` and ``voxel`` (KISS-ICP's own voxel
  size), its equal-budget partners ``voxel_eq`` / ``random_eq`` / ``fps_eq`` (same frames,
  same points per frame) and the same combination of every other model set, named
  ``<model>/<method>``;
- an equal-budget partner, a sweep row and ``voxel``: ``raw``;
- ``raw``: nothing (one row with an empty baseline).

Each comparison is the paired difference of APE RMSE (method minus baseline, m) with its
interval and a verdict: ``better`` / ``worse`` when the interval excludes 0, else ``tie``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.odometry.bootstrap import (
    BootstrapSettings,
    Interval,
    block_draws,
    paired,
    ratio_interval,
    rms_interval,
    unit_counts,
    verdict,
)

KEYPOINT_GROUPS = ("combo", "prior")


@dataclass
class Scored:
    """One row of a recording and its intervals (None without ground truth)."""

    row: dict
    model: str  # the model set, without a detector suffix ("" for baselines)
    detector: str  # "" for rows that do not depend on it
    ape: Interval | None = None  # APE translation RMSE, m
    rpe: Interval | None = None  # RPE translation RMSE per consecutive pair, m
    seg_trans: Interval | None = None  # segment translation error, %
    seg_rot: Interval | None = None  # segment rotation error, deg/m

    @property
    def key(self) -> str:
        """``model/method`` for keypoint rows (the baseline name other rows compare with)."""
        return f"{self.model}/{self.row['method']}"


def _model_and_detector(row: dict, detector: str) -> tuple[str, str]:
    if row["group"] in ("baseline", "sweep"):
        return "", ""
    model, det = row["model"], row.get("detector") or detector
    suffix = f" [{det}]"
    return (model[: -len(suffix)] if model.endswith(suffix) else model), det


def score_recording(rows: list[dict], settings: BootstrapSettings, detector: str) -> list[Scored]:
    """Intervals of every row of one recording (one set of frame draws for all of them)."""
    scored = [Scored(row, *_model_and_detector(row, detector)) for row in rows]
    with_errors = [s for s in scored if "ape" in s.row.get("series", {})]
    if not with_errors:
        return scored
    frames = len(with_errors[0].row["series"]["ape"])
    draws = block_draws(frames, settings)
    frame_counts = unit_counts(draws, frames)
    pair_counts = unit_counts(draws, frames - 1)
    level = settings.level
    for s in with_errors:
        series = s.row["series"]
        s.ape = rms_interval(np.asarray(series["ape"]), frame_counts, level)
        s.rpe = rms_interval(np.asarray(series["rpe"]), pair_counts, level)
        count = np.asarray(series["seg_count"])
        s.seg_trans = ratio_interval(100.0 * np.asarray(series["seg_trans"]), count,
                                     frame_counts, level)
        s.seg_rot = ratio_interval(np.asarray(series["seg_rot"]), count, frame_counts, level)
    return scored


def baselines_of(s: Scored, scored: list[Scored]) -> list[tuple[str, Scored]]:
    """(baseline name, baseline row) pairs `s` is judged against (see the module doc)."""
    group, method = s.row["group"], s.row["method"]
    plain = {x.row["method"]: x for x in scored if x.row["group"] == "baseline"}
    if group == "baseline" and method == "raw":
        return []
    if group not in KEYPOINT_GROUPS:
        return [("raw", plain["raw"])] if "raw" in plain else []
    out = [(name, plain[name]) for name in ("raw", "voxel") if name in plain]
    out += [
        (f"{x.row['method']}_eq", x)
        for x in scored
        if x.row["group"] == "equal_budget" and x.model == s.model and x.detector == s.detector
        and x.row["budget"] == f"match:{method}"
    ]
    if group == "combo":
        out += [
            (x.key, x)
            for x in scored
            if x.row["group"] == "combo" and x.row["method"] == method
            and x.detector == s.detector and x.model != s.model
        ]
    return out


@dataclass
class Comparison:
    """A row judged against one baseline (baseline None: a row judged against nothing)."""

    scored: Scored
    baseline: str
    other: Scored | None
    diff: Interval | None
    verdict: str


def too_short(scored: list[Scored], settings: BootstrapSettings) -> str:
    """Why a recording's rows are not ranked ("" when they are): fewer than
    ``settings.min_frames`` frames."""
    frames = max((s.row["frames"] for s in scored), default=0)
    if frames >= settings.min_frames:
        return ""
    return f"too short to rank ({frames} frames < {settings.min_frames})"


def comparisons(scored: list[Scored], settings: BootstrapSettings) -> list[Comparison]:
    """Every row against each of its baselines (rows without any: one entry, no baseline);
    on a recording too short to rank (:func:`too_short`) every verdict is ``tie``."""
    level, short = settings.level, too_short(scored, settings)
    out = []
    for s in scored:
        pairs = baselines_of(s, scored)
        if not pairs:
            out.append(Comparison(s, "", None, None, ""))
        for name, other in pairs:
            if s.ape is None or other.ape is None:
                out.append(Comparison(s, name, other, None, ""))
                continue
            diff = paired(s.ape, other.ape, level)
            out.append(Comparison(s, name, other, diff, "tie" if short else verdict(diff)))
    return out
