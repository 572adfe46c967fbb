"""The committed reference SR checkpoints: weights only, small, held-out scans named, usable."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from lidarenh.checkpoint import load_checkpoint, read_checkpoint
from lidarenh.data.split import parse_holdout

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = {
    "sr-range-x2.ckpt": ("configs/sr/edge_x2_range_plane.yaml", (2, 2)),
    "sr-range-beams-x4.ckpt": ("configs/sr/edge_beams_x4_range.yaml", (4, 1)),
}
TEST_SCANS = {"os1-128-city-3scans.bag": [2], "os0-128-lab-2scans": [1]}


def _reference(name: str) -> Path:
    path = ROOT / "checkpoints" / "reference" / name
    if not path.exists():
        pytest.skip(f"{path} has not been made yet (train/reference_checkpoint.py)")
    return path


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_weights_only_small_and_held_out_scans_listed(name):
    path = _reference(name)
    config, factors = REFERENCES[name]
    assert path.stat().st_size < 10 * 2**20
    ckpt = read_checkpoint(path)  # torch.load(weights_only=True)
    assert set(ckpt) == {"state_dict", "lidarenh"}  # no optimizer, loops or callbacks
    info = ckpt["lidarenh"]
    assert info["trained_by"] == config
    data = yaml.safe_load((ROOT / config).read_text())["data"]
    assert info["held_out"] == data["holdout"]
    held = parse_holdout(info["held_out"])
    for recording, scans in TEST_SCANS.items():  # the README's test scans never trained on
        assert set(scans) <= set(held[recording])
    net, info, kind = load_checkpoint(path, expected_kind="sr")
    assert kind == "sr" and tuple(info["factors"]) == factors == tuple(net.factors)
    x = torch.rand(1, 1, 8, 32) * 0.3 + 0.02
    with torch.no_grad():
        assert net(x).shape == (1, 1, 8 * factors[0], 32 * factors[1])


def test_x2_reference_is_an_odometry_super_resolver():
    from lidarenh.sampling.enhance import load_super_resolver

    resolver = load_super_resolver(_reference("sr-range-x2.ckpt"))
    assert np.isclose(float(resolver.info["normalization"]["scale"]), 100.0)
