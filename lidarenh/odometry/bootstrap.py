"""Block-bootstrap intervals of trajectory errors, and paired verdicts between two methods.

A trajectory's error statistics (APE RMSE over frames, RPE RMSE over consecutive pairs, KITTI
segment errors over start frames) are means over frames. Neighbouring frames' errors are
correlated (drift accumulates), so frames are resampled in blocks of consecutive frames (the
moving-block bootstrap, Kuensch 1989): each draw concatenates blocks of ``block`` frames that
start at uniformly drawn frames until it holds as many frames as the trajectory.

Every method of a recording is scored on the same frames, so one set of draws serves all of
them: a *paired* difference (method minus baseline) is computed draw by draw, and its 95 %
percentile interval says whether the difference is larger than what the choice of frames
alone would make. What the interval does not cover: another recording (one recording is one
sample of scenes), another run of KISS-ICP (deterministic here), another alignment (each
trajectory's SE(3) alignment is fitted once, on all its frames).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.errors import ConfigError


@dataclass
class BootstrapSettings:
    """Moving-block bootstrap: ``block`` consecutive frames per block (cut to half the
    recording on short ones), ``draws`` resamples, ``seed`` (fixed: the same config gives the
    same intervals), ``level`` of the two-sided percentile interval. Recordings of fewer
    than ``min_frames`` frames are too short to rank: every verdict on them is ``tie`` and
    the tables say why."""

    block: int = 10
    draws: int = 1000
    seed: int = 0
    level: float = 0.95
    min_frames: int = 10

    def __post_init__(self) -> None:
        if self.block < 1 or self.draws < 1 or not 0.0 < self.level < 1.0:
            raise ConfigError(
                f"bootstrap: expected block >= 1, draws >= 1 and 0 < level < 1, found "
                f"block {self.block}, draws {self.draws}, level {self.level}"
            )


def block_draws(frames: int, settings: BootstrapSettings) -> np.ndarray:
    """Frame indices of every draw, (draws, frames) int64: blocks of consecutive frames.

    The blocks are cut to at most half the recording (so a short recording still has more
    than one block to draw from); the draws depend only on `frames` and the settings.
    """
    if frames < 1:
        raise ValueError(f"block_draws: expected at least one frame, found {frames}")
    block = max(1, min(settings.block, frames // 2 or 1))
    blocks = -(-frames // block)  # ceil
    rng = np.random.default_rng([settings.seed, frames, block])
    starts = rng.integers(0, frames - block + 1, size=(settings.draws, blocks))
    idx = (starts[:, :, None] + np.arange(block)[None, None, :]).reshape(settings.draws, -1)
    return idx[:, :frames]


def unit_counts(draws: np.ndarray, units: int) -> np.ndarray:
    """How often each frame index < `units` appears in each draw, (draws, units) float64.

    Pairs (frame i to i + 1) and segments (starting at frame i) are indexed by their first
    frame, so the counts of the frame draws weight them; a draw's frames >= `units` (the last
    frame has no pair after it) carry no unit.
    """
    counts = np.zeros((len(draws), units))
    rows = np.repeat(np.arange(len(draws)), draws.shape[1])
    cols = draws.reshape(-1)
    keep = cols < units
    np.add.at(counts, (rows[keep], cols[keep]), 1.0)
    return counts


@dataclass
class Interval:
    """A statistic, its bootstrap interval and its value in every draw (for paired use)."""

    value: float
    lo: float
    hi: float
    samples: np.ndarray  # (draws,)


def _interval(value: float, samples: np.ndarray, level: float) -> Interval:
    tail = 50.0 * (1.0 - level)
    finite = samples[np.isfinite(samples)]
    if len(finite) == 0:
        return Interval(value, float("nan"), float("nan"), samples)
    lo, hi = np.percentile(finite, [tail, 100.0 - tail])
    return Interval(float(value), float(lo), float(hi), samples)


def rms_interval(values: np.ndarray, counts: np.ndarray, level: float) -> Interval:
    """RMS of per-unit `values` (n,) and its bootstrap interval from `counts` (draws, n)."""
    sq = np.asarray(values, float) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        samples = np.sqrt((counts @ sq) / counts.sum(axis=1))
    return _interval(float(np.sqrt(sq.mean())), samples, level)


def ratio_interval(
    numerator: np.ndarray, denominator: np.ndarray, counts: np.ndarray, level: float
) -> Interval:
    """sum(numerator) / sum(denominator) over units (e.g. segment error per metre) and its
    interval: each draw weights unit i by counts[:, i]."""
    num, den = np.asarray(numerator, float), np.asarray(denominator, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        samples = (counts @ num) / (counts @ den)
        value = float(num.sum() / den.sum()) if den.sum() > 0 else float("nan")
    return _interval(value, samples, level)


def paired(method: Interval, baseline: Interval, level: float) -> Interval:
    """method - baseline, draw by draw (the same frames in both), with its interval."""
    return _interval(method.value - baseline.value, method.samples - baseline.samples, level)


def verdict(diff: Interval) -> str:
    """``better`` (lower error) / ``worse`` when the paired interval excludes 0, else ``tie``."""
    if not np.isfinite(diff.lo) or not np.isfinite(diff.hi):
        return "tie"
    if diff.hi < 0.0:
        return "better"
    if diff.lo > 0.0:
        return "worse"
    return "tie"
