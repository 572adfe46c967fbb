"""The rings of a recording fitted on some of its sweeps hold on others (held out by
construction): simulated deskewed sweeps with a fast turn, with the OS0-64's uneven gaps and
with an OS1-64's even ones, fitted on some seeds and checked on another."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from lidarenh.errors import LidarEnhWarning
from lidarenh.sensor.elevation import point_angles
from lidarenh.sensor.projection import fit_geometry
from lidarenh.sensor.ring_fit import ring_elevations
from lidarenh.sensor.rows import point_rows
from tests.sensor.test_ring_search import EVEN, RINGS, deskewed_scan

TURNS = [((0.9, -0.5, 0.1), (0.0, 8.0, 20.0)), ((1.2, 0.3, 0.0), (5.0, -5.0, 60.0))]


def sweeps(seeds, rings):
    """Deskewed sweeps of the given seeds, walking and turning fast by turns, their points
    shuffled (in no sensor order, as BALM's: the rings must come from the elevations)."""
    out = []
    for s in seeds:
        p, ring = deskewed_scan(s, *TURNS[s % 2], rings=rings)
        order = np.random.default_rng(100 + s).permutation(len(p))
        out.append((p[order], ring[order]))
    return out


def assert_rings_are(found, rings):
    """The ring pattern to 0.2 deg (the floor rings, 1.5-5 m off, are moved most by the walk
    during the sweep), up to a common offset under 0.2 deg: a turn during the
    sweep tilts it on average, and each scan's tilt takes up any common offset."""
    offset = float(np.median(found - rings))
    assert abs(offset) < 0.2
    np.testing.assert_allclose(found - offset, rings, atol=0.2)


@pytest.mark.parametrize("rings", [RINGS, EVEN], ids=["uneven gaps", "even gaps"])
def test_rings_fitted_on_some_sweeps_hold_on_another(rings):
    fit = sweeps(range(8), rings)
    with warnings.catch_warnings():
        warnings.simplefilter("error", LidarEnhWarning)  # the runs of sweeps agree
        geometry = fit_geometry([p for p, _ in fit], columns=1024)
    assert geometry.H == len(rings)
    assert_rings_are(geometry.beam_altitude_deg, rings)
    for p, ring in sweeps([11, 12], rings):  # seeds the fit never saw
        rows = point_rows(geometry, p.astype(np.float64), np.ones(len(p), bool))
        assert np.mean(rows == ring) > 0.98


def test_a_known_count_is_kept_where_the_peaks_say_more():
    # two sweeps turning fast: their plain elevation combs hold more peaks than rings
    points = [p.astype(np.float64) for p, _ in sweeps([0, 1], RINGS)]
    elevations = [point_angles(p)[0] for p in points]
    ranges = [np.linalg.norm(p, axis=1) for p in points]
    altitude = ring_elevations(elevations, ranges, points, 64)
    assert len(altitude) == 64
    assert_rings_are(altitude, RINGS)
