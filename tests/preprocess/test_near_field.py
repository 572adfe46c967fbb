"""Colour spec version 4 (lab4-range): the range-rank input with each scan's near field measured
on the scan itself. The estimate reads the law of simulated scans whose near field is known (0 m
and 5 m), reads a real OS0's clamp, ignores the sensor's gain, falls back to the spec's value on
a scan too small to measure; the network input, the sampler's input from an exported card and a
version-3 checkpoint's dict all follow the spec."""

from __future__ import annotations

import dataclasses
from dataclasses import asdict

import numpy as np
import pytest

from lidarenh.checkpoint import checkpoint_spec
from lidarenh.errors import LidarEnhWarning
from lidarenh.io.sources import open_recording
from lidarenh.preprocess.colour import SPECS, ColourSpec, describe_spec, pseudo_colour
from lidarenh.preprocess.colour_input import (
    NEAR_FIELD_GRID_M,
    estimate_near_field_m,
    range_rank,
    source_input,
    stored_spec,
)
from lidarenh.sim.sequence import simulate_sequence
from tests.conftest import shared_path

SPEC4 = SPECS["lab4-range"]
OS0_32 = "ouster/OS-0-32-U1_v2.2.0_1024x10.pcap"


def _estimates(path) -> list[float]:
    return [estimate_near_field_m(f.signal, f.range, f.range > 0, 5.0)
            for f in open_recording(path)]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """The same simulated lab (2 scans) without and with a 5 m near field."""
    root = tmp_path_factory.mktemp("near_field")
    return {nf: simulate_sequence("lab-easy", 2, sensor="os0-128", out=root / f"lab{nf}",
                                  near_field_m=nf, workers=1) for nf in (0.0, 5.0)}


def test_estimate_reads_the_simulated_law(simulated):
    assert all(r0 <= 1.0 for r0 in _estimates(simulated[0.0]))  # 1/range^2 at every range
    assert all(4.0 <= r0 <= 6.0 for r0 in _estimates(simulated[5.0]))  # flat under 5 m


def test_estimate_on_a_real_os0_ignores_gain_and_falls_back_on_small_scans():
    frame = open_recording(str(shared_path(OS0_32)))[0]
    signal, rng = np.asarray(frame.signal, np.float32), np.asarray(frame.range)
    r0 = estimate_near_field_m(signal, rng, rng > 0, 5.0)
    assert 2.0 <= r0 <= 6.0, r0  # the real sensor's return stops growing under a few metres
    assert estimate_near_field_m(signal * 3.7, rng, rng > 0, 5.0) == r0
    # a few returns only (fewer same-surface neighbours than it needs): the spec's value
    few = np.zeros_like(rng, dtype=bool)
    few[:2, :40] = rng[:2, :40] > 0
    assert estimate_near_field_m(signal, rng, few, 3.0) == 3.0
    assert estimate_near_field_m(np.zeros_like(signal), rng, rng > 0, 5.0) == 5.0


def test_version_4_input_uses_each_scans_own_near_field(simulated):
    frame = open_recording(simulated[0.0])[0]
    pc = pseudo_colour(frame, SPEC4)
    valid = pc.valid.numpy()
    signal, rng = np.asarray(frame.signal, np.float32), np.asarray(frame.range)
    r0 = estimate_near_field_m(signal, rng, valid, 5.0)
    assert r0 in NEAR_FIELD_GRID_M and r0 <= 1.0
    seen = pc.net_input[0].numpy()
    assert np.allclose(seen, range_rank(signal, rng, valid, r0), atol=1e-6)
    # version 3 clamps at 5 m here, which re-orders this scan's near returns
    fixed = pseudo_colour(frame, SPECS["lab3-range"]).net_input[0].numpy()
    assert np.abs(fixed - seen).max() > 0.05
    # the sampler's path (an exported card's colour_spec dict) gives the same input
    card = stored_spec(asdict(SPEC4))
    assert np.allclose(source_input(card, ("signal", signal, rng), "card"), seen, atol=1e-6)


def test_spec_round_trip_and_old_checkpoints():
    assert "near field measured" in describe_spec(SPEC4)
    assert checkpoint_spec({"spec": asdict(SPEC4)}, "x.ckpt") == SPEC4
    # a version-3 dict (no near_field) is converted at load: fixed 5 m, as it was trained
    v3 = {**{k: v for k, v in asdict(SPECS["lab3-range"]).items() if k != "near_field"},
          "version": 3}
    with pytest.warns(LidarEnhWarning, match="x.ckpt: colour spec version 3 read as version 5"):
        assert checkpoint_spec({"spec": v3}, "x.ckpt") == SPECS["lab3-range"]
    with pytest.warns(LidarEnhWarning, match="version 3"):
        assert stored_spec(v3, "card").near_field == "fixed"
    with pytest.raises(ValueError, match="near_field"):
        ColourSpec(net_input="range_rank", near_field="guessed")
    assert dataclasses.replace(SPEC4, near_field="fixed") != SPEC4
