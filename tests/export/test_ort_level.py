"""The card names the onnxruntime optimisation level measured fastest at export; the runtime
opens the graph at it, and refuses a level it does not know."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.runtime import ORT_LEVELS, Backend, ExportedModel


@pytest.mark.parametrize("kind", ["sr", "colorize"])
def test_card_records_the_faster_level_and_both_timings(exported, kind):
    card = exported[(kind, "onnx")].card
    entry = card["onnxruntime"]
    assert set(entry["cpu_ms_one_thread"]) == {"extended", "all"}
    assert entry["graph_optimization"] == min(entry["cpu_ms_one_thread"],
                                              key=entry["cpu_ms_one_thread"].get)
    assert "onnxruntime" not in exported[(kind, "torchscript")].card


def test_every_level_gives_the_same_output(exported):
    path = exported[("sr", "onnx")].out / "model.onnx"
    x = np.random.default_rng(0).random((1, 1, 32, 128), dtype=np.float32)
    outputs = [Backend("onnx", path, threads=1, optimization=level)(x) for level in ORT_LEVELS]
    for other in outputs[1:]:
        assert np.abs(other - outputs[0]).max() < 1e-5


def test_unknown_level_is_refused_in_one_sentence(exported, tmp_path):
    folder = tmp_path / "model"
    shutil.copytree(exported[("sr", "onnx")].out, folder)
    card = json.loads((folder / "model.json").read_text())
    card["onnxruntime"]["graph_optimization"] = "turbo"
    (folder / "model.json").write_text(json.dumps(card))
    with pytest.raises(LidarEnhError, match=r"model.json: expected an onnxruntime "
                                            r"graph_optimization of basic, extended, all, "
                                            r"found 'turbo'$"):
        ExportedModel(folder)
