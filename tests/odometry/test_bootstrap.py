"""Block-bootstrap intervals and paired verdicts (lidarenh.odometry.bootstrap)."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.errors import ConfigError
from lidarenh.odometry.bootstrap import (
    BootstrapSettings,
    block_draws,
    paired,
    ratio_interval,
    rms_interval,
    unit_counts,
    verdict,
)


def _drift(n: int, rate: float, seed: int) -> np.ndarray:
    """Per-frame APE of a drifting odometry: a random walk of step `rate` m, non-negative."""
    rng = np.random.default_rng(seed)
    return np.abs(np.cumsum(rng.normal(0.0, rate, n)))


def test_draws_are_blocks_of_consecutive_frames_and_repeat_with_the_seed():
    settings = BootstrapSettings(block=5, draws=200, seed=3)
    draws = block_draws(47, settings)
    assert draws.shape == (200, 47)
    assert draws.min() >= 0 and draws.max() <= 46
    steps = np.diff(draws[:, :45].reshape(200, 9, 5), axis=2)
    assert (steps == 1).all()  # inside a block the frames follow each other
    assert np.array_equal(draws, block_draws(47, settings))
    assert not np.array_equal(draws, block_draws(47, BootstrapSettings(block=5, draws=200)))


def test_short_recordings_get_blocks_of_at_most_half_their_frames():
    draws = block_draws(6, BootstrapSettings(block=10, draws=50))
    starts = draws[:, ::3]
    assert draws.shape == (50, 6) and len(np.unique(starts)) > 1  # more than one block


def test_counts_weight_pairs_by_their_first_frame():
    draws = np.array([[0, 1, 2, 3], [3, 3, 3, 3]])
    counts = unit_counts(draws, 3)  # pairs 0-1, 1-2, 2-3
    assert counts.tolist() == [[1, 1, 1], [0, 0, 0]]


def test_rms_interval_holds_the_value_and_narrows_with_more_frames():
    settings = BootstrapSettings(block=10, draws=500)
    widths = []
    for n in (60, 600):
        errors = _drift(n, 0.02, 1)
        iv = rms_interval(errors, unit_counts(block_draws(n, settings), n), 0.95)
        assert iv.value == pytest.approx(np.sqrt(np.mean(errors**2)))
        assert iv.lo <= iv.value <= iv.hi
        widths.append((iv.hi - iv.lo) / iv.value)
    assert widths[1] < widths[0]


def test_ratio_interval_is_the_mean_per_unit_of_the_denominator():
    num, den = np.array([2.0, 4.0, 0.0, 6.0]), np.array([1.0, 2.0, 0.0, 3.0])
    counts = unit_counts(block_draws(4, BootstrapSettings(block=1, draws=100)), 4)
    iv = ratio_interval(num, den, counts, 0.95)
    assert iv.value == 2.0 and iv.lo == pytest.approx(2.0) and iv.hi == pytest.approx(2.0)


def test_a_method_that_drifts_half_as_much_is_better_and_the_baseline_worse():
    n, settings = 80, BootstrapSettings()
    counts = unit_counts(block_draws(n, settings), n)
    walk = _drift(n, 0.05, 7)
    good = rms_interval(0.5 * walk, counts, 0.95)
    base = rms_interval(walk, counts, 0.95)
    assert verdict(paired(good, base, 0.95)) == "better"
    assert verdict(paired(base, good, 0.95)) == "worse"


def test_two_methods_that_differ_by_noise_only_tie():
    n, settings = 80, BootstrapSettings()
    counts = unit_counts(block_draws(n, settings), n)
    walk = _drift(n, 0.05, 7)
    rng = np.random.default_rng(0)
    a = rms_interval(walk + rng.normal(0, 0.02, n), counts, 0.95)
    b = rms_interval(walk + rng.normal(0, 0.02, n), counts, 0.95)
    diff = paired(a, b, 0.95)
    assert diff.lo < 0 < diff.hi and verdict(diff) == "tie"


def test_pairing_sees_a_small_steady_gain_that_unpaired_intervals_hide():
    # the same drift plus a 3 % steady gain: the two intervals overlap, the paired one
    # excludes 0 (what pairing is for)
    n, settings = 80, BootstrapSettings()
    counts = unit_counts(block_draws(n, settings), n)
    walk = _drift(n, 0.05, 11)
    a, b = rms_interval(0.97 * walk, counts, 0.95), rms_interval(walk, counts, 0.95)
    assert a.hi > b.lo  # unpaired: overlapping
    assert verdict(paired(a, b, 0.95)) == "better"


@pytest.mark.parametrize("bad", [{"block": 0}, {"draws": 0}, {"level": 1.0}])
def test_bad_settings_are_one_sentence(bad):
    with pytest.raises(ConfigError, match="bootstrap: expected"):
        BootstrapSettings(**bad)
