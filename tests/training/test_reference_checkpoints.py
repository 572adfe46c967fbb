"""The committed reference SR checkpoints: weights only, small, held-out scans named, usable."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from lidarenh.checkpoint import load_checkpoint, read_checkpoint
from lidarenh.data.split import parse_holdout
from tests.conftest import REFERENCE_CONFIGS

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = {"sr-range-x2.ckpt": (2, 2), "sr-range-beams-x4.ckpt": (4, 1),
              "sr-range-x2-fast.ckpt": (2, 2)}
TEST_SCANS = {"os1-128-city-3scans.bag": [2], "os0-128-lab-2scans": [1]}


def _reference(name: str) -> Path:
    path = ROOT / "checkpoints" / "reference" / name
    if not path.exists():
        pytest.skip(f"{path} has not been made yet (train/reference_checkpoint.py)")
    return path


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_weights_only_small_and_held_out_scans_listed(name):
    path = _reference(name)
    factors = REFERENCES[name]
    assert path.stat().st_size < 10 * 2**20
    ckpt = read_checkpoint(path)  # torch.load(weights_only=True)
    assert set(ckpt) == {"state_dict", "lidarenh"}  # no optimizer, loops or callbacks
    info = ckpt["lidarenh"]
    assert info["held_out"] == config_holdout(name)  # the config that rebuilds it holds them out
    held = parse_holdout(info["held_out"])
    for recording, scans in TEST_SCANS.items():  # docs/model_zoo.md's test scans, never trained on
        assert set(scans) <= set(held[recording])
    net, info, kind = load_checkpoint(path, expected_kind="sr")
    assert kind == "sr" and tuple(info["factors"]) == factors == tuple(net.factors)
    x = torch.rand(1, 1, 8, 32) * 0.3 + 0.02
    with torch.no_grad():
        assert net(x).shape == (1, 1, 8 * factors[0], 32 * factors[1])


def config_holdout(name: str) -> list:
    """data.holdout of the config that rebuilds the shipped file `name`."""
    return yaml.safe_load(REFERENCE_CONFIGS[name].read_text())["data"]["holdout"]


def test_fast_references_are_the_sensor_rate_models_with_their_held_out_scans():
    """The realtime pair (the gated range model, nano1 signal) and the fast colorizer: a few
    kB to 0.6 MB, rebuilt by a committed config whose held-out scans they list."""
    from lidarenh.nets.colorizer import Colorizer
    from lidarenh.nets.fast_sr import FastSR

    expected = {"sr-range-x2-fast.ckpt": ("sr", FastSR), "sr-signal-x2-fast.ckpt": ("sr", FastSR),
                "colorize-fast.ckpt": ("colorize", Colorizer)}
    for name, (kind, cls) in expected.items():
        path = _reference(name)
        assert path.stat().st_size < 2**20
        info = read_checkpoint(path)["lidarenh"]
        assert info["held_out"] == config_holdout(name), name
        net, _, found = load_checkpoint(path, expected_kind=kind)
        assert isinstance(net, cls) and found == kind
        assert (ROOT / "checkpoints" / "reference" / path.stem / "model.json").is_file()
    gate, _, _ = load_checkpoint(_reference("sr-range-x2-fast.ckpt"))
    assert gate.config["combine"] == "gate" and gate.config["blocks"] == 1
    signal = read_checkpoint(_reference("sr-signal-x2-fast.ckpt"))["lidarenh"]
    assert signal["channel"] == "signal" and "balm-os0-64-70scans:52-69" in signal["held_out"]
    colour = read_checkpoint(_reference("colorize-fast.ckpt"))["lidarenh"]
    assert colour["held_out"] == ["os1-128-city-3scans.bag"] and colour["spec"]["version"] == 5
    assert colour["spec"]["near_field"] == "fixed"  # what version 3 meant: 5 m for every scan
    assert len(colour["calibration"]["gains"]) == 2


def test_x2_reference_is_an_odometry_super_resolver():
    from lidarenh.sampling.enhance import load_super_resolver

    resolver = load_super_resolver(_reference("sr-range-x2.ckpt"))
    assert np.isclose(float(resolver.info["normalization"]["scale"]), 100.0)


@pytest.mark.realdata
def test_downstream_reference_was_trained_with_the_objective_and_beats_bicubic_on_test_scans():
    """sr-signal-x2-fast-downstream: its config trains on posed BALM frame pairs with the
    repeatability term on, never reads the test scans 58-69, and on two of them the model's 2x
    signal is more than 1 dB above bicubic (the report: +2.67 dB pooled over 58-69)."""
    from lidarenh.training.sr_quality import open_scan, score_scan
    from tests.conftest import shared_path

    name = "sr-signal-x2-fast-downstream.ckpt"
    path = _reference(name)
    info = read_checkpoint(path)["lidarenh"]
    config = yaml.safe_load(REFERENCE_CONFIGS[name].read_text())
    assert info["trained_by"] == f"configs/models/{Path(name).stem}.yaml"
    assert config["model"]["repeatability_weight"] > 0 and config["data"]["pairs"] is True
    assert config["data"]["sources"] == ["../shared/data/real/balm-os0-64-70scans?scans=0-57"]
    assert info["held_out"] == config["data"]["holdout"] == ["balm-os0-64-70scans:52-57"]
    balm = shared_path("real/balm-os0-64-70scans")
    net, card, _ = load_checkpoint(path, expected_kind="sr")
    for scan in (60, 66):
        scores = score_scan(net, card, open_scan(f"{balm}:{scan}"))
        assert scores["sr"][0] > scores["bicubic"][0] + 1.0, (scan, scores["sr"], scores["bicubic"])
