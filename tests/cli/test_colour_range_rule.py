"""eval/studies/colour_range_rule.py on a real lab scan: the rule's b is exact when reflectivity
is signal x max(range, r0)^2 at that r0 and not at the others; r0 = inf is the plain signal rank; a
recording without signal is skipped scan by scan and exits 2 in one sentence."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from lidarenh.io.sources import open_recording
from lidarenh.preprocess.colour import AB_UNIT, pseudo_colour, rank_contrast, resolve_spec
from lidarenh.training.colour_metrics import chroma_l1
from tests.conftest import shared_path, tool


@pytest.fixture(scope="module")
def script():
    return tool("studies.colour_range_rule")


@pytest.fixture(scope="module")
def lab_frame():
    return open_recording(str(shared_path("bags/os0-128-lab-2scans")))[1]


def test_rule_is_exact_at_the_near_field_range_of_the_reflectivity(script, lab_frame):
    signal = np.asarray(lab_frame.signal, np.float32)
    rng = np.asarray(lab_frame.range, np.float32)
    frame = dataclasses.replace(lab_frame, reflectivity=signal * np.maximum(rng, 2.0) ** 2)
    pc = pseudo_colour(frame, resolve_spec("lab2"))
    target, mask = pc.chroma[None], pc.valid[None, None]
    a_only = target.clone()
    a_only[:, 1] = 0  # the rule's a is grey: its whole error is the target's |a| when b is exact
    errors, grey = script.scan_errors(frame, [0.0, 2.0, math.inf])
    assert errors[1] == pytest.approx(float(chroma_l1(a_only, target, mask)), rel=1e-4)
    assert errors[0] > errors[1] * 1.05 and errors[2] > errors[1] * 1.05
    assert grey > errors[1]


def test_infinite_r0_is_the_signal_rank(script, lab_frame):
    spec = resolve_spec("lab2")
    signal = np.asarray(lab_frame.signal, np.float32)
    valid = np.asarray(lab_frame.range) > 0
    chroma = script.rule_chroma(signal, np.asarray(lab_frame.range), valid, math.inf, spec)
    expected = spec.chroma * rank_contrast(signal, valid)
    assert np.abs(chroma[0]).max() == 0
    assert np.allclose(chroma[1] * AB_UNIT, expected, atol=1e-4)


def test_recording_without_signal_exits_2(script, capsys):
    city = str(shared_path("bags/os1-128-city-3scans.bag"))
    assert script.main([city]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert sum("skipping os1-128-city-3scans.bag:" in line for line in err) == 3
    assert err[-1].startswith("colour_range_rule: error: ") and "no scan with all three" in err[-1]
