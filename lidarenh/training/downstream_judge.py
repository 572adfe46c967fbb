"""How DownstreamScore judges a checkpoint: the downstream judge's intervals, on one recording.

One scoring of a network gives, per keypoint combination, the APE RMSE of its trajectory with
a block-bootstrap interval, and the paired difference with its equal-budget partner (the same
points per frame, kept by a sampler that needs no model: ``fps`` by default; see
lidarenh.odometry.equal_budget). The figures of a checkpoint are means over the combinations,
draw by draw, so they keep their intervals.

Choosing the best checkpoint (:func:`judged_better`): a checkpoint replaces the best so far
only when the paired interval of (its APE RMSE - the best's), over the same bootstrap draws
of the same frames, lies below 0. A tie keeps the earlier checkpoint: a smaller point
estimate inside the noise is not a reason to switch. On a recording with fewer than
``bootstrap.min_frames`` frames there is no interval to trust; the checkpoint with the lower
point estimate wins and the callback says so once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.odometry.bootstrap import BootstrapSettings, Interval, _interval, paired, verdict
from lidarenh.odometry.results import comparisons, score_recording


@dataclass
class Judged:
    """One checkpoint's downstream figures with their intervals (means over combinations)."""

    ape: Interval  # APE translation RMSE, m
    vs_partner: Interval | None  # keypoint set minus its equal-budget partner, m
    frames: int

    def figures(self, partner: str) -> dict[str, float]:
        out = {"ape_lo": self.ape.lo, "ape_hi": self.ape.hi}
        if self.vs_partner is not None:
            name = f"vs_{partner}_eq"
            out[name] = self.vs_partner.value
            out[f"{name}_lo"] = self.vs_partner.lo
            out[f"{name}_hi"] = self.vs_partner.hi
        return out


def mean_interval(intervals: list[Interval], level: float) -> Interval:
    """The mean of several statistics scored on the same draws, with its interval."""
    value = float(np.mean([i.value for i in intervals]))
    samples = np.mean(np.stack([i.samples for i in intervals]), axis=0)
    return _interval(value, samples, level)


def judge_rows(rows: list[dict], settings: BootstrapSettings, detector: str,
               partner: str | None) -> Judged | None:
    """The judged figures of one scoring's rows (None when no combination has ground-truth
    errors)."""
    scored = score_recording(rows, settings, detector)
    combos = [s for s in scored if s.row["group"] == "combo" and s.ape is not None]
    if not combos:
        return None
    ape = mean_interval([s.ape for s in combos], settings.level)
    diffs = [c.diff for c in comparisons(scored, settings)
             if c.scored.row["group"] == "combo" and c.baseline == f"{partner}_eq"
             and c.diff is not None]
    vs = mean_interval(diffs, settings.level) if partner and diffs else None
    return Judged(ape, vs, int(max(s.row["frames"] for s in combos)))


def judged_better(new: Judged, best: Judged | None, settings: BootstrapSettings) -> tuple[
        bool, Interval | None]:
    """(does `new` replace `best`, the paired difference new - best or None)."""
    if best is None:
        return True, None
    if len(new.ape.samples) != len(best.ape.samples) or new.frames != best.frames:
        raise ValueError(
            f"DownstreamScore: two scorings of one recording differ in frames ({new.frames} vs "
            f"{best.frames}) or draws; the recording changed during training"
        )
    diff = paired(new.ape, best.ape, settings.level)
    if new.frames < settings.min_frames:  # too short to rank: the point estimate decides
        return new.ape.value < best.ape.value, diff
    return verdict(diff) == "better", diff


def to_state(judged: Judged | None) -> dict | None:
    """A plain-data copy for a checkpoint's callback state (lists, no numpy)."""
    if judged is None:
        return None
    return {"value": judged.ape.value, "lo": judged.ape.lo, "hi": judged.ape.hi,
            "samples": [float(x) for x in judged.ape.samples], "frames": judged.frames}


def from_state(state: dict | None) -> Judged | None:
    if not state:
        return None
    ape = Interval(float(state["value"]), float(state["lo"]), float(state["hi"]),
                   np.asarray(state["samples"], float))
    return Judged(ape, None, int(state["frames"]))
