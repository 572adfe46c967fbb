"""Export of a colorizer whose network sees the range-rank input (colour spec net_input
"range_rank"): the graph takes L and that input, and the runtime computes the input from the
sampler's source as the in-process colorizer does."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError
from lidarenh.export import PARITY_TOLERANCE, export_checkpoint, exportable, model_input
from lidarenh.preprocess.paper import preprocess_signal
from lidarenh.runtime import ExportedColorizer, ExportedModel, load_exported
from lidarenh.sampling.enhance import load_colorizer
from tests.export.models import colorize_checkpoint


@pytest.fixture(scope="module")
def ranked(tmp_path_factory, lab):
    """A lab3-range checkpoint and its ONNX and TorchScript exports (parity on lab scan 0)."""
    root = tmp_path_factory.mktemp("ranked")
    ckpt = colorize_checkpoint(root / "ranked.ckpt", seed=4, spec="lab3-range")
    return ckpt, {fmt: export_checkpoint(ckpt, fmt, root / fmt, check_on=lab.path)
                  for fmt in ("onnx", "torchscript")}


def _scan(frame):
    """What the sampler hands the colorizer for a scan: sig (uint8) and (channel, signal,
    range)."""
    image = preprocess_signal(frame.signal, frame.valid)
    return image, ("signal", frame.signal, frame.range)


def test_card_says_the_graph_takes_luminance_and_the_range_rank_input(ranked):
    _, results = ranked
    for fmt, result in results.items():
        card = json.loads((result.out / "model.json").read_text())
        assert card["input"]["shape"] == [1, 2, "H", "W"], fmt
        assert card["colour_spec"]["net_input"] == "range_rank"
        assert card["parity"]["input_shape"] == [1, 2, 128, 1024]
        assert card["parity"]["max_abs_diff"] <= PARITY_TOLERANCE


def test_exported_graph_matches_the_checkpoint_on_the_other_real_scan(ranked, lab):
    ckpt, results = ranked
    net, info, kind = load_checkpoint(ckpt)
    module, multiple = exportable(net, kind, info)
    x = model_input(lab[1], kind, info, multiple)
    assert tuple(x.shape) == (1, 2, 128, 1024)
    # the second channel is the range rank, not L: a different image
    assert not torch.allclose(x[:, 0], x[:, 1])
    with torch.no_grad():
        eager = module(x).numpy()
    for fmt, result in results.items():
        ours = ExportedModel(result.out)(x.numpy())
        assert np.abs(ours - eager).max() <= PARITY_TOLERANCE, fmt


def test_runtime_colorizer_gives_the_in_process_colours(ranked, lab):
    """The sampler's call (image, source) on a real scan: the exported colorizer's sRGB is the
    checkpoint's, to one 8-bit step where rounding falls apart."""
    ckpt, results = ranked
    eager = load_colorizer(ckpt)
    image, source = _scan(lab[1])
    expected = eager(image, source)
    for fmt, result in results.items():
        colorizer = load_exported(result.out)
        assert isinstance(colorizer, ExportedColorizer) and colorizer.needs_range
        got = colorizer(image, source)
        assert got.shape == expected.shape and got.dtype == np.uint8
        diff = np.abs(got.astype(int) - expected.astype(int))
        assert diff.max() <= 1 and (diff > 0).mean() < 1e-3, fmt
        # a brighter sensor (gain x 3) gives the same input, hence the same colours
        brighter = colorizer(image, (source[0], source[1] * 3.0, source[2]))
        assert np.array_equal(brighter, got)


def test_runtime_colorizer_without_the_scan_is_refused_in_one_sentence(ranked, lab):
    _, results = ranked
    colorizer = load_exported(results["onnx"].out)
    image, _ = _scan(lab[0])
    with pytest.raises(LidarEnhError) as err:
        colorizer(image)
    message = str(err.value)
    assert "\n" not in message and "range_rank" in message and str(results["onnx"].out) in message


def test_card_whose_spec_disagrees_with_the_graph_is_refused(ranked, tmp_path):
    """A card edited to a luminance spec beside a 2-channel graph: one sentence at load."""
    import shutil

    _, results = ranked
    folder = tmp_path / "edited"
    shutil.copytree(results["onnx"].out, folder)
    card = json.loads((folder / "model.json").read_text())
    card["colour_spec"]["net_input"] = "luminance"
    (folder / "model.json").write_text(json.dumps(card))
    with pytest.raises(LidarEnhError, match="input channels"):
        ExportedColorizer(folder)
