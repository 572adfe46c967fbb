"""Combinations are data: defined once in lidarenh.sampling.combos, picked by name in configs,
new ones from YAML; bad entries are one sentence."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from lidarenh.errors import LidarEnhError
from lidarenh.sampling.combos import (
    EXTRA_COMBOS,
    PAPER_COMBOS,
    combos_from_mapping,
    load_combos,
    paper_combos,
)

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def test_paper_table():
    combos = {c.name: c.images for c in paper_combos()}
    assert list(combos) == [*PAPER_COMBOS, *EXTRA_COMBOS]
    assert combos["comb_4"] == ("rng", "rng_2r", "sig", "sig_c", "sig_2r", "sig_2r_c")
    assert [c.name for c in paper_combos(with_extra=False)] == [f"comb_{i}" for i in range(7)]


def test_configs_pick_built_in_combos_by_name_and_never_restate_them():
    built_in = set(PAPER_COMBOS) | set(EXTRA_COMBOS)
    for path in sorted(CONFIGS.rglob("*.yaml")):
        combos = (yaml.safe_load(path.read_text()) or {}).get("combos")
        if isinstance(combos, dict):
            assert not set(combos) & built_in, f"{path} restates {set(combos) & built_in}"
        elif isinstance(combos, list):
            assert {c.name for c in combos_from_mapping(combos)} == set(combos)
    assert not (CONFIGS / "eval" / "combos.yaml").exists()


def test_names_pick_built_in_combos_in_order():
    picked = combos_from_mapping(["rng_rng2r", "comb_0"])
    assert [(c.name, c.images) for c in picked] == [
        ("rng_rng2r", ("rng", "rng_2r")),
        ("comb_0", ("rng", "sig", "sig_2r")),
    ]
    with pytest.raises(LidarEnhError, match="expected names from comb_0.*found 'comb_9'"):
        combos_from_mapping(["comb_9"])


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
