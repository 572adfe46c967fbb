"""Export: ONNX and TorchScript give the checkpoint's output, at any size, and refuse damage."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError
from lidarenh.export import PARITY_TOLERANCE, export_checkpoint, exportable, model_input
from lidarenh.runtime import (
    ExportedColorizer,
    ExportedModel,
    ExportedSuperResolver,
    load_exported,
    sha256_file,
)
from tests.conftest import shared_path

CASES = [("sr", "onnx"), ("sr", "torchscript"), ("colorize", "onnx"), ("colorize", "torchscript")]


def _one_sentence(message: str) -> None:
    assert "\n" not in message and "Traceback" not in message
    assert message.count(": expected ") == 1, message


@pytest.mark.parametrize("kind, fmt", CASES)
def test_export_writes_the_model_and_a_card_that_describes_it(exported, kind, fmt):
    result = exported[(kind, fmt)]
    card = json.loads((result.out / "model.json").read_text())
    model = result.out / card["file"]
    assert card["kind"] == kind and card["backend"] == fmt
    assert card["sha256"] == sha256_file(model)
    assert sorted(p.name for p in result.out.iterdir()) == sorted(["model.json", model.name])
    assert card["parity"]["max_abs_diff"] <= PARITY_TOLERANCE
    assert {"lidarenh", "torch", "onnxruntime"} <= set(card["versions"])
    assert card["training"]["epoch"] == 3 and card["training"]["global_step"] == 120
    assert card["metrics"] == {"best/downstream/ape_trans_rmse": 0.125,
                               "last/downstream/ape_trans_rmse": 0.25}
    assert card["downstream"] == {"ape_trans_rmse": 0.125}
    if kind == "sr":
        assert card["scale"] == 2 and card["channel"] == "signal"
        assert card["normalization"] == {"channel": "signal", "transform": "log1p",
                                         "scale": 8192.0}
        assert card["output"]["shape"] == [1, 1, "2H", "2W"]
    else:
        assert card["pad_multiple"] == 16 and card["output"]["shape"] == [1, 3, "H", "W"]
        assert card["colour_spec"]["luminance"] == "signal"


@pytest.mark.parametrize("kind", ["sr", "colorize"])
def test_parity_on_real_scans(exported, checkpoints, kind):
    """The card's check ran on the lab bag; its other scan agrees within 1e-4 too (both
    formats; this is also the 128 x 1024 size)."""
    from lidarenh.io.sources import open_recording

    lab = shared_path("bags/os0-128-lab-2scans")
    net, info, _ = load_checkpoint(checkpoints[kind])
    module, multiple = exportable(net, kind)
    x = model_input(open_recording(lab)[1], kind, info, multiple)
    assert tuple(x.shape) == (1, 1, 128, 1024)
    with torch.no_grad():
        eager = module(x).numpy()
    for fmt in ("onnx", "torchscript"):
        result = exported[(kind, fmt)]
        assert result.card["parity"]["input"] == f"{lab}#0"
        assert result.card["parity"]["input_shape"] == [1, 1, 128, 1024]
        ours = ExportedModel(result.out)(x.numpy())
        assert ours.shape == eager.shape
        assert np.abs(ours - eager).max() <= PARITY_TOLERANCE, fmt


@pytest.mark.parametrize("kind", ["sr", "colorize"])
def test_exported_model_runs_at_other_sizes(exported, checkpoints, kind):
    """Height and width are dynamic: 256 x 512 and 40 x 200 (not multiples of the colorizer's
    16: the runtime pads and crops) give the eager output in both formats."""
    net, _, _ = load_checkpoint(checkpoints[kind])
    module, _ = exportable(net, kind)
    for h, w in ((256, 512), (40, 200)):
        x = torch.rand(1, 1, h, w, generator=torch.Generator().manual_seed(7))
        with torch.no_grad():
            eager = module(x).numpy()
        for fmt in ("onnx", "torchscript"):
            ours = ExportedModel(exported[(kind, fmt)].out)(x.numpy())
            assert ours.shape == ((1, 1, 2 * h, 2 * w) if kind == "sr" else (1, 3, h, w))
            assert np.abs(ours - eager).max() <= PARITY_TOLERANCE, (fmt, h, w)


def test_runtime_models_have_the_in_process_call_signatures(exported):
    sr = load_exported(exported[("sr", "onnx")].out)
    colorizer = load_exported(exported[("colorize", "torchscript")].out)
    assert isinstance(sr, ExportedSuperResolver) and isinstance(colorizer, ExportedColorizer)
    rng = np.random.default_rng(0)
    image = rng.uniform(0, 3000, (32, 128)).astype(np.float32)
    valid = rng.random((32, 128)) > 0.2
    up = sr(image * valid, valid)
    assert up.shape == (64, 256) and up.dtype == np.float32
    assert (up[np.repeat(np.repeat(~valid, 2, 0), 2, 1)] == 0).all()
    grey = (rng.random((32, 128)) * 255).astype(np.uint8)
    grey[:, :8] = 0
    rgb = colorizer(grey)
    assert rgb.shape == (32, 128, 3) and rgb.dtype == np.uint8
    assert (rgb[:, :8] == 0).all() and rgb[:, 8:].any()


def _copy(result, tmp_path, name):
    folder = tmp_path / name
    shutil.copytree(result.out, folder)
    return folder


def _rewrite_card(folder, **changes):
    card = json.loads((folder / "model.json").read_text())
    card.update(changes)
    (folder / "model.json").write_text(json.dumps(card))


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_corrupt_model_file_is_refused_by_its_checksum(exported, tmp_path, fmt):
    folder = _copy(exported[("sr", fmt)], tmp_path, "flipped")
    model = folder / exported[("sr", fmt)].card["file"]
    data = bytearray(model.read_bytes())
    data[len(data) // 2] ^= 0xFF
    model.write_bytes(bytes(data))
    with pytest.raises(LidarEnhError, match="another checksum") as err:
        ExportedSuperResolver(folder)
    _one_sentence(str(err.value))


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_truncated_model_with_matching_checksum_is_refused_by_the_backend(
    exported, tmp_path, fmt
):
    folder = _copy(exported[("sr", fmt)], tmp_path, "truncated")
    model = folder / exported[("sr", fmt)].card["file"]
    model.write_bytes(model.read_bytes()[: model.stat().st_size // 3])
    _rewrite_card(folder, sha256=sha256_file(model))
    with pytest.raises(LidarEnhError, match=f"a loadable {fmt} model") as err:
        ExportedModel(folder)
    _one_sentence(str(err.value))


def test_card_beside_other_weights_is_refused(exported, tmp_path):
    """An SR card next to the colorizer's graph (checksum re-made to match): the graph's output
    is not what the card says, so the folder is refused."""
    folder = _copy(exported[("sr", "onnx")], tmp_path, "swapped")
    colour = exported[("colorize", "onnx")]
    shutil.copy(colour.out / colour.card["file"], folder / "model.onnx")
    with pytest.raises(LidarEnhError, match="another checksum") as err:
        ExportedModel(folder)
    _one_sentence(str(err.value))
    _rewrite_card(folder, sha256=sha256_file(folder / "model.onnx"))
    with pytest.raises(LidarEnhError, match=r"giving \(1, 1, 32, 64\)") as err:
        ExportedModel(folder)
    _one_sentence(str(err.value))


def test_card_problems_are_one_sentence(exported, tmp_path):
    folder = _copy(exported[("colorize", "onnx")], tmp_path, "card")
    with pytest.raises(LidarEnhError, match="an exported 'sr' model") as err:
        ExportedSuperResolver(folder)
    _one_sentence(str(err.value))
    (folder / "model.json").write_text("{not json")
    with pytest.raises(LidarEnhError, match="invalid JSON") as err:
        load_exported(folder)
    _one_sentence(str(err.value))
    (folder / "model.json").unlink()
    with pytest.raises(LidarEnhError, match="no model.json") as err:
        load_exported(folder)
    _one_sentence(str(err.value))


@pytest.mark.slow
def test_failed_parity_writes_nothing(checkpoints, tmp_path):
    out = tmp_path / "never"
    lab = shared_path("bags/os0-128-lab-2scans")
    with pytest.raises(LidarEnhError, match="not written"):
        export_checkpoint(checkpoints["sr"], "onnx", out, check_on=lab, tolerance=1e-12)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_arguments_fail_before_any_work(checkpoints, exported, tmp_path):
    with pytest.raises(LidarEnhError, match="unknown export format"):
        export_checkpoint(checkpoints["sr"], "tflite", tmp_path / "x")
    with pytest.raises(LidarEnhError, match="output folder exists"):
        export_checkpoint(checkpoints["sr"], "onnx", exported[("sr", "onnx")].out)
    with pytest.raises(LidarEnhError, match="no such file"):
        export_checkpoint(tmp_path / "missing.ckpt", "onnx", tmp_path / "y")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
