"""Every built-in scene gives an Ouster-like scan; the corridor is degenerate along its axis."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.sim import SCENES, build_scene
from lidarenh.sim.geometry import sim_geometry
from lidarenh.sim.motion import LinePath, SensorMotion
from lidarenh.sim.scan import ScanSimulator

GEOMETRY = sim_geometry("os0-128", 512, 10.0)


@pytest.fixture(scope="module")
def scans():
    out = {}
    for name in SCENES:
        sim = ScanSimulator(build_scene(name, seed=0, duration_s=5.0), GEOMETRY)
        out[name] = sim.scan(1.0, np.random.default_rng(0))
    return out


@pytest.mark.parametrize("name", SCENES)
def test_scene_scan_looks_like_an_ouster_scan(scans, name):
    scan = scans[name]
    valid = scan.range_mm > 0
    outdoor = name in ("road", "forest")
    assert (0.5 if outdoor else 0.9) < valid.mean() <= 1.0
    assert scan.range[valid].min() > 0.2 and scan.range[valid].max() <= 50.2
    for image in (scan.signal, scan.reflectivity, scan.near_ir):
        values = image[valid].astype(np.float64)
        assert values.std() > 0.1 * values.mean() > 0  # texture, not a flat field
    if outdoor:  # the sky: no return, but bright ambient light
        assert not valid[GEOMETRY.beam_altitude_deg > 30].all()


def test_near_ir_darker_indoors(scans):
    indoor = max(np.median(scans[n].near_ir) for n in ("lab-easy", "lab-hard", "hall", "corridor"))
    outdoor = min(np.median(scans[n].near_ir) for n in ("road", "forest"))
    assert outdoor > 5 * indoor


def test_retroreflective_signs(scans):
    """Signs (albedo > 1) read as reflectivity above 100, as retroreflectors do on an Ouster."""
    for name in ("road", "lab-easy"):
        assert (scans[name].reflectivity > 100).sum() > 20
    assert (scans["corridor"].reflectivity > 100).any()  # the nearby signs; far ones graze


def test_corridor_geometry_is_degenerate_along_its_axis_but_texture_is_not():
    """Two static scans 1 m apart along the axis: same ranges, different signal."""
    corridor = build_scene("corridor", seed=0)
    scans = []
    for x in (0.0, 1.0):
        motion = SensorMotion(LinePath((x, 0.0), 0.0), 1.3, yaw="fixed")
        sim = ScanSimulator(dataclasses.replace(corridor, motion=motion), GEOMETRY)
        hits, _, _ = sim.hits(0.0)
        scans.append((hits.distance, sim.scan(0.0, np.random.default_rng(0))))
    (d0, s0), (d1, s1) = scans
    seen = (d0 < 60) & (d1 < 60)  # the end walls, 200 m away, are far beyond the 50 m range
    assert seen.mean() > 0.99
    np.testing.assert_allclose(d0[seen], d1[seen], atol=1e-6)  # geometry identical
    both = (s0.range_mm > 0) & (s1.range_mm > 0)
    changed = np.abs(s0.reflectivity.astype(int) - s1.reflectivity.astype(int))[both] > 15
    assert changed.mean() > 0.02  # posters, doors and signs moved in the image


def test_unknown_scene_is_one_sentence():
    with pytest.raises(LidarEnhError, match="unknown scene 'beach'.*road, forest"):
        build_scene("beach")
