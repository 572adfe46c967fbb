"""Every reference checkpoint ships with its ONNX export, and the export is of these weights."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.export import exportable
from lidarenh.io.paths import sha256_file

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "checkpoints" / "reference"
NAMES = ["sr-range-x2", "sr-range-beams-x4", "sr-signal-x2", "colorize"]


@pytest.mark.parametrize("name", NAMES)
def test_reference_onnx_folder_is_the_export_of_the_checkpoint(name):
    import onnxruntime as ort

    folder = REFERENCE / name
    card = json.loads((folder / "model.json").read_text())
    assert card["backend"] == "onnx" and sha256_file(folder / card["file"]) == card["sha256"]
    assert (folder / card["file"]).stat().st_size < 10 * 2**20
    net, info, kind = load_checkpoint(REFERENCE / f"{name}.ckpt")
    assert card["kind"] == kind
    module, multiple = exportable(net, kind, info)
    channels = card["input"]["shape"][1]  # 2: the reference colorizer's L and range ranks
    assert channels == (2 if kind == "colorize" else 1)
    x = torch.rand(1, channels, 32, 64, generator=torch.Generator().manual_seed(0)) * 0.3 + 0.02
    with torch.no_grad():
        eager = module(x).numpy()
    session = ort.InferenceSession(str(folder / card["file"]), providers=["CPUExecutionProvider"])
    exported = session.run(None, {session.get_inputs()[0].name: x.numpy()})[0]
    assert exported.shape == eager.shape
    assert np.abs(exported - eager).max() < 1e-4


def test_shipped_colorizer_folder_gives_the_checkpoints_colours_in_the_sampler():
    """The reference colorizer sees range ranks: through the Enhancer on a real BALM scan
    (which it never saw), its ONNX folder and its checkpoint give the same sig_c to one
    8-bit step."""
    from lidarenh.io.sources import open_recording
    from lidarenh.runtime import load_exported
    from lidarenh.sampling.enhance import Enhancer, load_colorizer
    from tests.conftest import shared_path

    frame = open_recording(shared_path("real/balm-os0-64-70scans"))[60]
    eager = Enhancer(colorizer=load_colorizer(REFERENCE / "colorize.ckpt"))(frame, ["sig_c"])
    onnx = Enhancer(colorizer=load_exported(REFERENCE / "colorize"))(frame, ["sig_c"])
    diff = np.abs(eager["sig_c"].astype(int) - onnx["sig_c"].astype(int))
    assert eager["sig_c"].shape == (64, 2048, 3) and eager["sig_c"].any()
    assert diff.max() <= 1 and (diff > 0).mean() < 1e-3
