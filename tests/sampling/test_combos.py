"""Combinations are data: the paper's table resolves from YAML, bad entries are one sentence."""

from __future__ import annotations

from pathlib import Path

import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.sampling.combos import PAPER_COMBOS, load_combos, paper_combos

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "eval" / "combos.yaml"


def test_paper_combos_resolve_from_the_shipped_yaml():
    combos = {c.name: c.images for c in load_combos(CONFIG)}
    for name, images in PAPER_COMBOS.items():
        assert combos[name] == images
    assert combos["comb_4"] == ("rng", "rng_2r", "sig", "sig_c", "sig_2r", "sig_2r_c")


def test_user_combo_from_yaml(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("mine: [rng, sig_c]\nonly_range: rng\n")
    combos = load_combos(path)
    assert [(c.name, c.images) for c in combos] == [
        ("mine", ("rng", "sig_c")),
        ("only_range", ("rng",)),
    ]
    assert combos[0].needs_colour and not combos[0].needs_sr
    assert combos[0].missing({"range"}, have_sr=False, have_colour=True) == "channel signal absent"


def test_unknown_image_kind_is_one_sentence(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("combos:\n  x: [rng, depth]\n")
    with pytest.raises(LidarEnhError, match="bad.yaml.*image kinds.*depth"):
        load_combos(path)


def test_range_only_combos_need_no_signal():
    runnable = [c.name for c in paper_combos() if c.missing({"range"}, True, True) is None]
    assert runnable == ["rng_only", "rng_rng2r"]
