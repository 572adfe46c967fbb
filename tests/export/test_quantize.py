"""int8 export: a smaller QDQ graph, calibrated on real frames, PSNR parity in the card, run by
the runtime and the sampler unchanged; a model below the PSNR floor is not written."""

from __future__ import annotations

import json

import numpy as np
import onnx
import pytest

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.export import export_checkpoint, model_input
from lidarenh.io.sources import open_recording
from lidarenh.quantize import Int8Settings, calibration_frames, int8_parity
from lidarenh.runtime import load_exported, sha256_file
from lidarenh.sampling.sampler import Sampler
from tests.conftest import shared_path
from tests.export.models import sr_checkpoint

ONE_FRAME = Int8Settings(frames=1)  # the lab bag's other scan; enough for MinMax ranges


@pytest.fixture(scope="module")
def float_exports(checkpoints, exported, tmp_path_factory):
    """kind -> float ONNX ExportResult: a CARN x2 signal SR with 16 features (the session's
    8-feature one has so few weights that the int8 graph's scales and QDQ nodes outweigh
    them) and the session's tiny colorizer."""
    root = tmp_path_factory.mktemp("float16")
    sr = sr_checkpoint(root / "sr16.ckpt", channel="signal", features=16, seed=3)
    lab = shared_path("bags/os0-128-lab-2scans")
    return {"sr": export_checkpoint(sr, "onnx", root / "sr", check_on=lab),
            "colorize": exported[("colorize", "onnx")]}


@pytest.fixture(scope="module")
def int8_exports(float_exports, tmp_path_factory):
    """kind -> ExportResult of the int8 export, parity on the lab bag's scan 0."""
    lab = shared_path("bags/os0-128-lab-2scans")
    root = tmp_path_factory.mktemp("int8")
    return {kind: export_checkpoint(result.card["source_checkpoint"], "onnx", root / kind,
                                    check_on=lab, int8=ONE_FRAME)
            for kind, result in float_exports.items()}


@pytest.mark.parametrize("kind", ["sr", "colorize"])
def test_int8_export_is_smaller_and_its_card_reports_psnr_against_float(int8_exports, float_exports,
                                                                         kind):
    result = int8_exports[kind]
    card = json.loads((result.out / "model.json").read_text())
    model = result.out / card["file"]
    float_model = float_exports[kind].out / "model.onnx"
    assert sorted(p.name for p in result.out.iterdir()) == ["model.json", "model.onnx"]
    assert card["sha256"] == sha256_file(model)
    quant = card["quantization"]
    assert quant["bytes"] == model.stat().st_size < 0.7 * float_model.stat().st_size
    assert quant["float_bytes"] == float_model.stat().st_size
    assert quant["format"] == "qdq" and quant["per_channel"] is True
    # calibrated on the bag's other scan, never on the parity scan
    assert quant["calibration"]["input"].endswith("os0-128-lab-2scans scans 1")
    ops = {node.op_type for node in onnx.load(str(model)).graph.node}
    assert {"QuantizeLinear", "DequantizeLinear"} <= ops
    parity = card["parity"]
    assert parity["input"].endswith("#0") and parity["input_shape"] == [1, 1, 128, 1024]
    assert parity["psnr_db"] >= card["parity"]["min_psnr_db"] == 30.0
    assert 0 < parity["mae"] < parity["max_abs_diff"]  # really quantized, and close
    assert parity["float_graph"]["max_abs_diff"] <= 1e-4


@pytest.mark.parametrize("kind", ["sr", "colorize"])
def test_card_psnr_is_what_the_runtime_gives_on_the_parity_scan(int8_exports, float_exports, kind):
    lab = open_recording(shared_path("bags/os0-128-lab-2scans"))
    info = {"channel": "signal", "normalization": float_exports["sr"].card["normalization"]}
    multiple = float_exports[kind].card["pad_multiple"]
    x = model_input(lab[0], kind, info, multiple).numpy()
    float_out = load_exported(float_exports[kind].out, threads=1).model(x)
    int8_out = load_exported(int8_exports[kind].out, threads=1).model(x)
    measured = int8_parity(float_out, int8_out)
    assert measured["psnr_db"] == pytest.approx(int8_exports[kind].card["parity"]["psnr_db"],
                                                abs=0.05)


@pytest.mark.slow
def test_sampler_runs_int8_models_unchanged(int8_exports, float_exports):
    """Same combo, float and int8 models: both sample the lab bag, mostly the same points."""
    rec = open_recording(shared_path("bags/os0-128-lab-2scans"))
    picked = {}
    for name, models in (("float", float_exports), ("int8", int8_exports)):
        sampler = Sampler.from_exported(models["sr"].out, models["colorize"].out, combo="comb_0")
        picked[name] = [sampler(frame) for frame in rec]
    for float_idx, int8_idx in zip(picked["float"], picked["int8"], strict=True):
        assert len(int8_idx) > 0
        assert np.isin(int8_idx, float_idx).mean() > 0.5


@pytest.mark.slow
def test_int8_below_the_psnr_floor_is_not_written(checkpoints, tmp_path):
    out = tmp_path / "refused"
    with pytest.raises(LidarEnhError, match=r"PSNR against the float model \(expected at least "
                                            r"200\.0 dB\); not written"):
        export_checkpoint(checkpoints["sr"], "onnx", out, check_on=shared_path(
            "bags/os0-128-lab-2scans"), int8=Int8Settings(frames=1, min_psnr_db=200.0))
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_int8_needs_onnx(checkpoints, tmp_path):
    with pytest.raises(ConfigError, match="int8 quantization needs --format onnx"):
        export_checkpoint(checkpoints["sr"], "torchscript", tmp_path / "ts", int8=ONE_FRAME)
    assert not (tmp_path / "ts").exists()


def test_calibration_frames_take_a_scan_range_and_skip_the_parity_scan():
    lab = shared_path("bags/os0-128-lab-2scans")
    frames, text = calibration_frames(f"{lab}:1-1", 8)
    assert len(frames) == 1 and text.endswith("scans 1")
    frames, text = calibration_frames(lab, 8, exclude=0)
    assert len(frames) == 1 and text.endswith("scans 1")
    with pytest.raises(ConfigError, match="expected scans within 0-1"):
        calibration_frames(f"{lab}:0-5", 8)


def test_a_one_channel_image_folder_calibrates_an_sr_model(float_exports):
    """TIERS 8-bit signal PNGs: the frames make the same network input as scoring reads."""
    tiers = shared_path("real/tiers-os0-128-signal-png")
    frames, text = calibration_frames(f"{tiers}?channel=signal&scale=256:0-199", 3)
    assert len(frames) == 3 and text.endswith("scans 0,100,199")
    card = float_exports["sr"].card
    x = model_input(frames[1], "sr", card)
    image, valid = frames[1].channel("signal"), frames[1].valid
    assert x.shape == (1, 1, *image.shape) and image.max() > 255  # sensor units, not 8 bit
    assert (x[0, 0].numpy()[~valid] == 0).all() and (x[0, 0].numpy()[valid] > 0).any()
    assert frames[1].range is None
