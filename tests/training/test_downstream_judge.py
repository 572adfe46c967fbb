"""How DownstreamScore chooses a checkpoint: by the judge's paired interval, ties keep the
earlier one (lidarenh.training.downstream_judge)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from lidarenh.odometry.bootstrap import BootstrapSettings, block_draws, rms_interval, unit_counts
from lidarenh.training.downstream_judge import Judged, from_state, judged_better, to_state
from tests.conftest import shared_path

SETTINGS = BootstrapSettings(draws=500)


def judged(ape_per_frame: np.ndarray, settings: BootstrapSettings = SETTINGS) -> Judged:
    """A checkpoint's judged APE from its per-frame errors (the judge's own draws)."""
    frames = len(ape_per_frame)
    counts = unit_counts(block_draws(frames, settings), frames)
    return Judged(rms_interval(ape_per_frame, counts, settings.level), None, frames)


def test_a_clearly_lower_error_replaces_the_best_and_a_tie_keeps_it():
    rng = np.random.default_rng(0)
    base = np.abs(rng.normal(0.5, 0.2, 60))  # per-frame APE of the best so far, m
    best = judged(base)
    better, diff = judged_better(judged(0.5 * base), best, SETTINGS)
    assert better and diff.hi < 0.0
    # 1 % lower on average but noisy frame by frame: inside the noise, the best stays
    noisy = base * (0.99 + rng.normal(0.0, 0.2, 60))
    better, diff = judged_better(judged(np.abs(noisy)), best, SETTINGS)
    assert not better and diff.lo < 0.0 < diff.hi
    assert judged_better(best, None, SETTINGS) == (True, None)  # the first one scored


def test_too_short_recordings_fall_back_to_the_point_estimate():
    base = np.array([0.3, 0.5, 0.4])
    short = BootstrapSettings(draws=200, min_frames=10)
    assert judged_better(judged(base * 0.999, short), judged(base, short), short)[0]
    assert not judged_better(judged(base * 1.001, short), judged(base, short), short)[0]


def test_scorings_of_different_frames_are_refused():
    with pytest.raises(ValueError, match="differ in frames"):
        judged_better(judged(np.ones(20)), judged(np.ones(30)), SETTINGS)


def test_the_best_survives_a_checkpoint_round_trip():
    best = judged(np.linspace(0.1, 1.0, 40))
    back = from_state(to_state(best))
    assert back.frames == 40 and back.ape.value == best.ape.value
    assert np.array_equal(back.ape.samples, best.ape.samples)
    assert not judged_better(back, best, SETTINGS)[0]  # itself: a tie


@pytest.mark.slow
def test_the_same_network_scored_twice_on_balm_is_chosen_once():
    import torch

    from lidarenh.nets.carn import CARN
    from lidarenh.training.downstream import DownstreamScore

    torch.manual_seed(0)
    module = SimpleNamespace(
        net=CARN(in_channels=1, features=8, scale=2, skip="bicubic"),
        hparams={"channel": "range", "scale": 2,
                 "normalization": {"channel": "range", "transform": "linear", "scale": 100.0}},
    )
    callback = DownstreamScore(str(shared_path("real/balm-os0-64-70scans")), max_scans=12,
                               combos={"rng_rng2r": ["rng", "rng_2r"]})
    first = callback.score(module)
    assert first["ape_lo"] <= first["ape_trans_rmse"] <= first["ape_hi"]
    assert first["vs_fps_eq_lo"] <= first["vs_fps_eq"] <= first["vs_fps_eq_hi"]
    assert callback.choose(0) == {"selections": 1.0, "best_epoch": 0.0}
    again = callback.score(module)
    assert again["ape_trans_rmse"] == first["ape_trans_rmse"]  # deterministic pipeline
    chosen = callback.choose(1)
    assert chosen["selections"] == 1.0 and chosen["best_epoch"] == 0.0
    assert chosen["vs_best"] == 0.0
