"""Elevation rings of a scan deskewed while the sensor moved: the search finds the ring each
point came from where a fit from the nearest rings keeps the next ring."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.sensor import ring_search
from lidarenh.sensor.elevation import nearest_ring
from lidarenh.sensor.rows import elevation_rows

# 64 rings with the OS0-64's uneven gaps (alternately ~1.1 and ~1.75 deg), top first
RINGS = 45.0 - np.concatenate([[0.0], np.cumsum(np.tile([1.1, 1.75], 32)[:63])])
EVEN = np.linspace(22.5, -22.5, 64)  # an OS1-64's even 0.7 deg gaps: no pattern to read


def deskewed_scan(seed: int, speed, turn, columns: int = 1024, rings=RINGS):
    """A 64-ring, 0.1 s sweep of a room (walls 3-15 m, the floor 1.5 m down) from a sensor
    moving at `speed` (m/s) and turning at `turn` (deg/s about x, y, z), each point moved to
    where the sweep ends as a deskew does: (N, 3) float32 points and (N,) the true rings. The
    sweep starts and ends at azimuth +-180 deg (an Ouster's seam)."""
    rng = np.random.default_rng(seed)
    ring = np.repeat(np.arange(len(rings)), columns)
    azimuth = np.tile(np.linspace(-np.pi, np.pi, columns, endpoint=False), len(rings))
    e = np.radians(rings[ring] + rng.normal(0, 0.02, ring.size))
    d = np.stack([np.cos(e) * np.cos(azimuth), np.cos(e) * np.sin(azimuth), np.sin(e)], -1)
    wall = np.tile(rng.uniform(3, 15, columns), len(rings))
    floor = np.where(d[:, 2] < 0, 1.5 / np.maximum(-d[:, 2], 1e-6), np.inf)
    p = d * np.minimum(wall / np.cos(e), floor)[:, None]
    before_end = 0.1 * ((azimuth + np.pi) / (2 * np.pi) - 1.0)  # s, <= 0
    p = p + np.cross(np.radians(turn) * before_end[:, None], p) \
        + np.asarray(speed) * before_end[:, None]
    return p.astype(np.float32), ring


def rows_of(p, first_guess_only: bool = False, rings=RINGS) -> np.ndarray:
    """The rows elevation_rows gives, or those of the first guess alone (kept whatever its
    share of points on rings)."""
    valid = np.ones(len(p), bool)
    if not first_guess_only:
        return elevation_rows(rings, p, valid)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ring_search, "STILL_SHARE", 0.0)
        return elevation_rows(rings, p, valid)


@pytest.mark.parametrize("seed, speed, turn", [
    (0, (0.9, -0.5, 0.1), (0.0, 8.0, 20.0)),  # walking, pitching
    (1, (1.2, 0.3, 0.0), (5.0, -5.0, 60.0)),  # faster, turning
])
def test_a_deskewed_moving_scan_gets_its_rings(seed, speed, turn):
    p, ring = deskewed_scan(seed, speed, turn)
    elevation = np.degrees(np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1])))
    assert np.mean(nearest_ring(RINGS, elevation) == ring) < 0.92  # plain elevations
    assert np.mean(rows_of(p, first_guess_only=True) == ring) < 0.97
    rows = rows_of(p)
    assert np.mean(rows == ring) > 0.99
    # the rest lie beside the seam, where the turn carried points of the sweep's start
    azimuth = np.degrees(np.arctan2(p[:, 1], p[:, 0]))[rows != ring]
    assert np.all(np.abs(azimuth) > 180.0 - 360.0 / 32)


def test_a_moving_scan_with_even_ring_gaps_gets_its_rings_too():
    # no gap pattern tells one ring from the next; the ends of the ring set and the smoothness
    # along the azimuth have to
    p, ring = deskewed_scan(1, (1.2, 0.3, 0.0), (5.0, -5.0, 60.0), rings=EVEN)
    elevation = np.degrees(np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1])))
    assert np.mean(nearest_ring(EVEN, elevation) == ring) < 0.8
    assert np.mean(rows_of(p, first_guess_only=True, rings=EVEN) == ring) < 0.95
    assert np.mean(rows_of(p, rings=EVEN) == ring) > 0.985


def test_a_scan_from_a_still_origin_keeps_the_first_guess():
    p, ring = deskewed_scan(2, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert np.array_equal(rows_of(p), ring)
    assert np.array_equal(rows_of(p, first_guess_only=True), ring)


def test_the_viterbi_path_follows_the_points_not_a_lone_sector():
    # 8 sectors, 5 offsets: every sector scores offset 2 best but sector 3 (a little for 4)
    score = np.full((8, 5), 10.0)
    score[:, 2] = 100.0
    score[3, 4], score[3, 2] = 105.0, 100.0
    guess = np.zeros(8)
    path = ring_search.viterbi(score, np.full(8, 100.0), 1.0, 0.15, guess)
    assert np.array_equal(path, np.full(8, 2))  # two steps of 2 cost more than 5 points
    path = ring_search.viterbi(score, np.full(8, 100.0), 1.0, 0.0, guess)
    assert path[3] == 4 and np.all(np.delete(path, 3) == 2)  # no smoothness: each its best
