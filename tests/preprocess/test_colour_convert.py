"""Older colour specs (versions 1-4, and colorizers that ranked their input inside) -> version 5:
the same behaviour on real scans, at load (one warning line) or by `lidarenh convert-spec`, and
one sentence naming the file and version where version 5 cannot express the old behaviour."""

from __future__ import annotations

import json
import shutil
import warnings
from dataclasses import asdict

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import checkpoint_spec, load_checkpoint, read_checkpoint
from lidarenh.cli import main
from lidarenh.errors import LidarEnhError, LidarEnhWarning
from lidarenh.io.sources import open_recording
from lidarenh.preprocess.colour import SPECS, ColourSpec, compose_rgb, pseudo_colour
from lidarenh.preprocess.colour_convert import FIELDS, convert_record, convert_spec
from lidarenh.preprocess.colour_input import luminance_ranks
from lidarenh.preprocess.paper import preprocess_signal
from tests.conftest import ROOT, shared_path

REFERENCE = ROOT / "checkpoints" / "reference"
LAB = "bags/os0-128-lab-2scans"
# the specs as lidarenh versions 1-4 stored them (version 3 and 4: the shipped colorizers'
# before conversion); each meant the preset named beside it
V1 = {"kind": "lab", "luminance": "signal", "fallback_luminance": "reflectivity",
      "chroma": 60.0, "softness": 2.0, "p_thresh": 240, "gamma": 1.5}
V2 = {**V1, "version": 2, "exposure": "paper", "normalise": "rank", "percentiles": [2.0, 98.0],
      "auto_gamma": 0.5}
V3 = {**V2, "version": 3, "net_input": "range_rank", "near_field_m": 5.0}
V4 = {**V3, "version": 4, "near_field": "estimated"}
MEANT = [(V1, "lab"), (V2, "lab2"), (V3, "lab3-range"), (V4, "lab4-range"),
         ({**V2, "exposure": "auto"}, "lab2-auto")]


@pytest.mark.parametrize(("old", "preset"), MEANT, ids=[p for _, p in MEANT])
def test_each_old_version_becomes_the_spec_it_meant(old, preset, data_path):
    new, args = convert_spec(old, None, "x.ckpt")
    assert list(new) == list(FIELDS) and args is None
    assert ColourSpec(**new) == SPECS[preset]
    if preset in ("lab", "lab3-range"):  # what a scan gives, under the converted spec
        frame = open_recording(data_path(LAB))[1]
        pc = pseudo_colour(frame, ColourSpec(**new))
        ref = pseudo_colour(frame, preset)
        assert torch.equal(pc.chroma, ref.chroma) and torch.equal(pc.net_input, ref.net_input)


def test_rank_input_becomes_the_luminance_rank_input_or_is_refused():
    new, args = convert_spec(V2, {"widths": [8, 16, 32, 32], "rank_input": True}, "r.ckpt")
    assert new["net_input"] == "luminance_rank" and args == {"widths": [8, 16, 32, 32]}
    assert ColourSpec(**new) == SPECS["lab2-rank"]
    assert convert_spec(V3, {"rank_input": False}, "r.ckpt")[1] == {}
    with pytest.raises(LidarEnhError, match=r"^r\.ckpt: .*a version-3 network that ranks its "
                                            r"range_rank input again \(rank_input\)$"):
        convert_spec(V3, {"rank_input": True}, "r.ckpt")
    card = {"kind": "colorize", "colour_spec": V2,
            "net": {"init_args": {"rank_input": True}}}
    with pytest.raises(LidarEnhError, match=r"^m\.json: .*version-2 graph that ranks its input "
                                            r"inside itself"):
        convert_record(card, "m.json", "colour_spec")
    with pytest.raises(LidarEnhError, match=r"x\.ckpt: expected a colour spec of version 1 to 5,"
                                            r" found version 7"):
        convert_spec({**V4, "version": 7}, None, "x.ckpt")
    with pytest.raises(LidarEnhError, match="the unknown key 'hue' in its version-2 spec"):
        convert_spec({**V2, "hue": 3}, None, "x.ckpt")
    current = {k: v for k, v in asdict(SPECS["lab4-range"]).items() if k != "near_field"}
    with pytest.raises(LidarEnhError, match="version-5 colour spec with every field, found no "
                                            "'near_field'"):  # version 5 leaves nothing out
        convert_record({"spec": current}, "x.ckpt")


def _old_copy(name: str, spec: dict, tmp_path, net_args: dict | None = None):
    """The shipped checkpoint `name` with its colour spec put back to `spec` (an old one)."""
    ckpt = read_checkpoint(REFERENCE / f"{name}.ckpt")
    ckpt["lidarenh"]["spec"] = spec
    if net_args:
        ckpt["lidarenh"]["net"]["init_args"].update(net_args)
    path = tmp_path / f"{name}-old.ckpt"
    torch.save(ckpt, path)
    return path


@pytest.mark.slow
@pytest.mark.parametrize(("name", "old"), [("colorize", V4), ("colorize-fast", V3)])
def test_shipped_colorizers_are_current_and_colour_as_their_old_spec_did(name, old, tmp_path):
    shipped = REFERENCE / f"{name}.ckpt"
    info = read_checkpoint(shipped)["lidarenh"]
    assert info["spec"]["version"] == 5 and info["spec_converted_from"] == old["version"]
    assert convert_spec(old, None, "x")[0] == dict(info["spec"], percentiles=[2.0, 98.0])
    lab = shared_path(LAB)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the shipped file loads without a conversion warning
        assert main(["colorize", str(shipped), str(lab), "--scan", "1",
                     "--out", str(tmp_path / "new")]) == 0
    with pytest.warns(LidarEnhWarning, match=f"colour spec version {old['version']} read as "
                                             "version 5"):
        assert main(["colorize", str(_old_copy(name, old, tmp_path)), str(lab), "--scan", "1",
                     "--out", str(tmp_path / "old")]) == 0
    png = "os0-128-lab-2scans_00001_colour.png"
    assert (tmp_path / "new" / png).read_bytes() == (tmp_path / "old" / png).read_bytes()


def test_convert_spec_rewrites_a_checkpoint_once_and_refuses_in_one_sentence(tmp_path, capsys):
    old = _old_copy("colorize-fast", V3, tmp_path)
    out = tmp_path / "converted.ckpt"
    assert main(["convert-spec", str(old), str(out)]) == 0
    assert "colour spec version 3 -> 5" in capsys.readouterr().out
    before, after = read_checkpoint(old), read_checkpoint(out)
    assert after["lidarenh"]["spec"] == convert_spec(V3, None, "x")[0]
    assert "version 5" in after["lidarenh"]["spec_doc"]
    assert all(torch.equal(v, after["state_dict"][k]) for k, v in before["state_dict"].items())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        net, info, _ = load_checkpoint(out, expected_kind="colorize")
        assert checkpoint_spec(info, str(out)) == SPECS["lab3-range"]
    assert main(["convert-spec", str(out), str(out)]) == 0  # current: nothing written
    assert "already colour spec version 5" in capsys.readouterr().out
    # a network that ranked a range-rank input: no version-5 spec says that
    bad = _old_copy("colorize-fast", V3, tmp_path, {"rank_input": True})
    assert main(["convert-spec", str(bad), str(tmp_path / "bad.ckpt")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and "version-3" in err[0]
    assert not (tmp_path / "bad.ckpt").exists()
    sr = REFERENCE / "sr-range-x2.ckpt"  # not a colorizer
    assert main(["convert-spec", str(sr), str(tmp_path / "sr.ckpt")]) == 2
    assert "found a 'sr' checkpoint" in capsys.readouterr().err
    assert not (tmp_path / "sr.ckpt").exists()


@pytest.mark.slow
def test_an_old_rank_input_checkpoint_loads_as_the_luminance_rank_input(tmp_path, data_path):
    from lidarenh.sampling.enhance import load_colorizer

    path = _old_copy("colorize-fast", V2, tmp_path, {"rank_input": True})
    with pytest.warns(LidarEnhWarning, match="version 2 read as version 5"):
        model = load_colorizer(path)
    assert model.spec.net_input == "luminance_rank" and "rank_input" not in model.net.config
    frame = open_recording(data_path(LAB))[1]
    image = preprocess_signal(frame.signal, frame.valid)  # uint8, as the sampler makes it
    rgb = model(image)
    ranks = luminance_ranks(image.astype(np.float32) / 255.0)
    with torch.inference_mode():
        chroma = model.net(torch.from_numpy(ranks)[None, None])
    lum = torch.from_numpy(image.astype(np.float32) / 255.0)[None, None]
    expected = np.rint(compose_rgb(lum, chroma)[0].permute(1, 2, 0).numpy() * 255).astype(np.uint8)
    expected[image == 0] = 0
    assert np.array_equal(rgb, expected)


def test_an_old_exported_card_is_converted_at_load(tmp_path, data_path):
    from lidarenh.runtime import ExportedColorizer

    folder = tmp_path / "colorize-fast"
    shutil.copytree(REFERENCE / "colorize-fast", folder)
    card = json.loads((folder / "model.json").read_text())
    card["colour_spec"] = V3
    (folder / "model.json").write_text(json.dumps(card))
    with pytest.warns(LidarEnhWarning, match="version 3 read as version 5"):
        old = ExportedColorizer(folder)
    new = ExportedColorizer(REFERENCE / "colorize-fast")
    assert asdict(ColourSpec(**vars(old.spec))) == asdict(ColourSpec(**vars(new.spec)))
    frame = open_recording(data_path(LAB))[1]
    image = preprocess_signal(frame.signal, frame.valid)
    source = ("signal", np.asarray(frame.signal, np.float32), np.asarray(frame.range))
    assert np.array_equal(old(image, source), new(image, source))
    out = tmp_path / "converted.json"
    assert main(["convert-spec", str(folder), str(out)]) == 0
    assert json.loads(out.read_text())["colour_spec"] == new.info["colour_spec"]
