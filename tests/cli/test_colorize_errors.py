"""`lidarenh colorize`: a checkpoint's bad colour spec is one sentence; narrow inputs work."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch

from lidarenh.cli import main
from lidarenh.preprocess.colour import compose_rgb
from lidarenh.runtime import ExportedColorizer
from tests.export.models import colorize_checkpoint


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A tiny-preset Colorizer checkpoint (its pad multiple is 2**4 = 16)."""
    return colorize_checkpoint(tmp_path_factory.mktemp("colorize") / "colorize.ckpt", seed=3)


def with_spec(checkpoint, tmp_path, **changes):
    """A copy of `checkpoint` whose colour spec has `changes` applied."""
    ckpt = torch.load(checkpoint, map_location="cpu", weights_only=True)
    ckpt["lidarenh"]["spec"] = {**ckpt["lidarenh"]["spec"], **changes}
    path = tmp_path / "changed.ckpt"
    torch.save(ckpt, path)
    return path


def signal_npy(tmp_path, shape):
    """A folder with one positive float32 'SR output' image of `shape`, as upsample writes."""
    folder = tmp_path / "sr"
    folder.mkdir()
    rng = np.random.default_rng(0)
    np.save(folder / "scan.npy", rng.uniform(10, 3000, shape).astype(np.float32))
    return folder


@pytest.mark.parametrize(("changes", "found"), [
    ({"hue": 0.5}, "the unknown key 'hue'"),
    ({"kind": "hsv"}, "ColourSpec.kind: expected 'lab' or 'rgb', found 'hsv'"),
])
def test_bad_spec_is_one_sentence_and_writes_nothing(checkpoint, tmp_path, capsys, changes, found):
    bad = with_spec(checkpoint, tmp_path, **changes)
    out = tmp_path / "out"
    assert main(["colorize", str(bad), str(signal_npy(tmp_path, (16, 32))), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"lidarenh colorize: error: {bad}: expected ") and err.count("\n") == 1
    assert found in err
    assert not out.exists()


@pytest.mark.parametrize("shape", [(16, 5), (3, 40), (2, 1)])
def test_input_smaller_than_the_pad_multiple(checkpoint, tmp_path, shape):
    out = tmp_path / "out"
    assert main(["colorize", str(checkpoint), str(signal_npy(tmp_path, shape)), "--out",
                 str(out)]) == 0
    colour = cv2.imread(str(out / "scan_colour.png"))
    assert colour.shape == (*shape, 3) and colour.any()


def test_exported_colorizer_on_a_narrow_image_matches_the_network(checkpoint, tmp_path):
    from lidarenh.checkpoint import load_checkpoint
    from lidarenh.export import export_checkpoint

    folder = export_checkpoint(checkpoint, "onnx", tmp_path / "onnx").out
    exported = ExportedColorizer(folder)
    net, _, _ = load_checkpoint(checkpoint)
    lum = np.random.default_rng(1).integers(1, 256, (16, 6)).astype(np.float32)  # 6 < 16 columns
    x = torch.from_numpy(lum / 255.0)[None, None]  # (1, 1, 16, 6)
    with torch.inference_mode():
        eager = compose_rgb(x, net(x)).numpy()  # (1, 3, 16, 6) sRGB in [0, 1]
    graph = exported.model(x.numpy())  # padded by wrap-around to 16 columns and cropped back
    assert graph.shape == eager.shape == (1, 3, 16, 6)
    np.testing.assert_allclose(graph, eager, atol=1e-4)
    assert exported(lum.astype(np.uint8)).shape == (16, 6, 3)
