"""Equal-budget subsamplers (lidarenh.odometry.budgets) on a real scan and on simple clouds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lidarenh.errors import ConfigError
from lidarenh.odometry.budgets import SAMPLERS, BudgetSampler, parse_budget
from tests.conftest import shared_path

BALM = "real/balm-os0-64-70scans"


@pytest.fixture(scope="module")
def balm_scan():
    """xyz (N, 3) of one real BALM scan (a 64-beam, 2048-column sensor)."""
    from lidarenh.io.sources import open_recording

    frame = open_recording(str(shared_path(BALM)))[10]
    idx = np.unique(frame.point_index[frame.point_index >= 0])
    from lidarenh.sampling.sampler import points_of

    return points_of(frame, idx)[0]


def _gap(xyz: np.ndarray) -> float:
    """Median distance from each kept point to its nearest kept neighbour, metres."""
    d, _ = cKDTree(xyz).query(xyz, k=2)
    return float(np.median(d[:, 1]))


@pytest.mark.realdata
@pytest.mark.parametrize("k", [150, 700, 3000])
def test_every_sampler_keeps_exactly_k_distinct_points_of_a_real_scan(balm_scan, k):
    sampler = BudgetSampler(balm_scan, frame=10)
    for kind in SAMPLERS:
        idx = sampler.sample(kind, k)
        assert len(idx) == k and len(np.unique(idx)) == k, kind
        assert idx.min() >= 0 and idx.max() < len(balm_scan)


@pytest.mark.realdata
def test_fps_and_voxel_spread_the_budget_wider_than_random(balm_scan):
    sampler = BudgetSampler(balm_scan, frame=10)
    gaps = {kind: _gap(balm_scan[sampler.sample(kind, 500)]) for kind in SAMPLERS}
    # random follows the scan's density (crowded near the sensor); fps spreads widest
    assert gaps["fps"] > gaps["voxel"] > gaps["random"]
    assert gaps["fps"] > 3 * gaps["random"]


@pytest.mark.realdata
def test_the_same_frame_and_seed_give_the_same_points(balm_scan):
    a, b = BudgetSampler(balm_scan, 3, seed=1), BudgetSampler(balm_scan, 3, seed=1)
    other = BudgetSampler(balm_scan, 4, seed=1)
    for kind in SAMPLERS:
        assert np.array_equal(a.sample(kind, 400), b.sample(kind, 400))
    assert not np.array_equal(a.sample("random", 400), other.sample("random", 400))


def test_fps_prefix_is_the_smaller_fps_sample():
    rng = np.random.default_rng(0)
    xyz = rng.uniform(-10, 10, (2000, 3))
    big = BudgetSampler(xyz, 0)
    small = BudgetSampler(xyz, 0)
    assert set(small.sample("fps", 50)) <= set(big.sample("fps", 300))


def test_budgets_over_the_cloud_keep_every_point_and_zero_keeps_none():
    xyz = np.random.default_rng(1).normal(size=(40, 3))
    sampler = BudgetSampler(xyz, 0)
    for kind in SAMPLERS:
        assert len(sampler.sample(kind, 100)) == 40
        assert len(sampler.sample(kind, 0)) == 0


def test_sweep_entries_are_points_or_percent_of_raw():
    assert parse_budget(500, 80_000) == 500
    assert parse_budget("2%", 80_000) == 1600
    for bad in ("0%", "abc%", 0, -3, True, "500"):
        with pytest.raises(ConfigError, match="budgets: expected"):
            parse_budget(bad, 80_000)
