"""The shipped reference signal SR model, checkpoints/reference/sr-signal-x2.ckpt: weights only,
under 10 MB, trained by its committed config, taken by every SR consumer (upsample, export,
sr_quality), its committed ONNX export the same model, and the quality claimed in
docs/model_zoo.md."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
import yaml

from lidarenh.checkpoint import load_checkpoint
from lidarenh.data.split import parse_holdout
from lidarenh.io.paths import split_query
from tests.conftest import REFERENCE_CONFIGS, ROOT, WEIGHTS, shared_path, tool

CKPT = ROOT / "checkpoints" / "reference" / "sr-signal-x2.ckpt"
EXPORTED = ROOT / "checkpoints" / "reference" / "sr-signal-x2"
CONFIG = REFERENCE_CONFIGS["sr-signal-x2.ckpt"]  # stage 3 of 3
TIERS = "real/tiers-os0-128-signal-png"
LAB = "bags/os0-128-lab-2scans"


def test_reference_is_weights_only_small_and_held_out_by_its_config():
    assert CKPT.stat().st_size < 10 * 2**20
    ckpt = torch.load(CKPT, map_location="cpu", weights_only=True)  # no pickled objects
    assert set(ckpt) == {"state_dict", "lidarenh"}  # no optimizer, loops or callbacks
    info = ckpt["lidarenh"]
    assert (info["kind"], info["channel"], info["scale"]) == ("sr", "signal", 2)
    assert info["normalization"] == {"channel": "signal", "transform": "log1p", "scale": 8192.0}
    config = yaml.safe_load(CONFIG.read_text())
    assert info["held_out"] == config["data"]["holdout"]
    assert info["epoch"] == config["trainer"]["max_epochs"] - 1  # the end of the schedule
    # the model zoo's test images are among the scans the config never trained on
    assert "tiers-os0-128-signal-png:200-299" in info["held_out"]
    assert "balm-os0-64-70scans:52-69" in info["held_out"]
    net, loaded, kind = load_checkpoint(CKPT, expected_kind="sr", scale=2)
    assert kind == "sr" and not net.training
    weights = sum(v.numel() for v in ckpt["state_dict"].values())
    assert weights == sum(p.numel() for p in net.parameters())


def test_validation_and_test_sets_are_disjoint_parts_of_the_hold_out():
    """eval/studies/signal_sr_table.py's validation sets (where settings are chosen) and test sets
    (docs/model_zoo.md's table) are scans every stage's config holds out, and never the same
    scans."""
    script = tool("studies.signal_sr_table")
    held = parse_holdout(yaml.safe_load(CONFIG.read_text())["data"]["holdout"])
    for stage in sorted(CONFIG.parent.glob("sr-signal-x2-stage*.yaml")) + [CONFIG]:
        holdout = yaml.safe_load(stage.read_text()).get("data", {}).get("holdout")
        assert parse_holdout(holdout) == held, stage  # every stage restates the same hold-out

    def scans(sets: dict) -> set[tuple[str, int]]:
        out = set()
        for items in sets.values():
            for item in items:
                path, _, index = item.rpartition(":")
                out.add((split_query(path)[0].name, int(index)))
        return out

    validation, test = scans(script.VALIDATION_SETS), scans(script.TEST_SETS)
    assert len(validation) == 32 and len(test) == 60 and not validation & test
    for name, index in validation | test:
        assert index in held[name], (name, index)


def test_committed_onnx_export_is_this_checkpoint():
    card = json.loads((EXPORTED / "model.json").read_text())
    assert (card["kind"], card["channel"], card["scale"]) == ("sr", "signal", 2)
    onnx = pytest.importorskip("onnxruntime")
    session = onnx.InferenceSession(str(EXPORTED / card["file"]),
                                    providers=["CPUExecutionProvider"])
    net, _, _ = load_checkpoint(CKPT)
    gen = torch.Generator().manual_seed(3)
    lr = 0.8 + 0.3 * torch.rand(1, 1, 16, 64, generator=gen)  # normalised signal units
    with torch.inference_mode():
        eager = net(lr).numpy()
    name = session.get_inputs()[0].name
    exported = session.run(None, {name: lr.numpy()})[0]
    assert exported.shape == (1, 1, 32, 128)
    assert np.abs(exported - eager).max() < 1e-4


def test_sr_quality_and_upsample_take_it(tmp_path, capsys):
    tiers = shared_path(TIERS)
    quality = tool("sr_quality")
    assert quality.main([str(CKPT), f"{tiers}?channel=signal&scale=256:260"]) == 0
    rows = {r.split()[1]: float(r.split()[2]) for r in capsys.readouterr().out.splitlines()
            if r.startswith("tiers-os0-128-signal-png:260")}
    assert rows["sr"] > max(rows["bicubic"], rows["nearest"])  # a held-out test image
    from lidarenh.cli import main

    out = tmp_path / "up"
    assert main(["upsample", str(CKPT), str(shared_path(LAB)), "--out", str(out),
                 "--scan", "1"]) == 0
    sr = np.load(next(out.glob("*signal_x2.npy")))
    assert sr.shape == (256, 2048) and sr.dtype == np.float32
    assert 10 < np.median(sr[sr > 0]) < 8192  # photon counts


@pytest.mark.slow
def test_model_zoo_quality_table_on_held_out_real_signal():
    """docs/model_zoo.md's table: on the held-out TIERS block and BALM scans (each set and
    pooled) the reference beats the better of bicubic and nearest and the camera-pretrained
    CARN-M, by the margins the model zoo states: +1.0 dB pooled over the better interpolation
    (issue 13; this model measures +1.10), and above the camera-pretrained CARN-M on every set."""
    shared_path(TIERS), shared_path("real/balm-os0-64-70scans")
    camera = shared_path("carn_m-div2k.pth", WEIGHTS)
    script = tool("studies.signal_sr_table")
    torch.set_num_threads(min(2, torch.get_num_threads()))
    text, numbers = script.table(script.score_sets(CKPT, camera, script.TEST_SETS))
    for by_method in numbers.values():
        ref, camera_psnr = by_method[script.METHODS[0]][0], by_method[script.METHODS[1]][0]
        assert ref > max(by_method["bicubic"][0], by_method["nearest"][0]) + 0.3, text
        assert ref > camera_psnr + 2.0, text
    ref = numbers["pooled"][script.METHODS[0]][0]
    pooled = numbers["pooled"]
    assert ref >= max(pooled["bicubic"][0], pooled["nearest"][0]) + 1.0, text
    zoo = (ROOT / "docs" / "model_zoo.md").read_text()  # it shows the numbers this run measures
    row = next(line for line in zoo.splitlines()
               if line.startswith(f"| {script.METHODS[0]} | pooled |"))
    assert abs(float(row.split("|")[4]) - ref) <= 0.02, (row, ref)
