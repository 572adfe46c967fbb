"""Export of the gated sensor-rate range model (FastSR combine="gate"): the ONNX graph gives the
checkpoint's depths on a real scan, and the runtime keeps the gate's promise (no output outside
the span of the depths it interpolates) after its denormalisation and mask."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import inference_spec, load_checkpoint
from lidarenh.export import PARITY_TOLERANCE, export_checkpoint, exportable, model_input
from lidarenh.nets.fast_sr import FastSR
from lidarenh.runtime import load_exported
from tests.export.models import RANGE_NORM, save_checkpoint


@pytest.fixture(scope="module")
def gated(tmp_path_factory, lab):
    """A random gate checkpoint (a gate far from 0.5) and its ONNX export, parity on lab scan 0."""
    root = tmp_path_factory.mktemp("gated")
    torch.manual_seed(5)
    net = FastSR(features=8, blocks=1, groups=2, combine="gate")
    torch.nn.init.normal_(net.to_subpixels.weight, std=2.0)
    info = inference_spec("sr", net, "net.", channel="range", scale=2, scales=[2],
                          normalization=RANGE_NORM, degradation="area",
                          data={"sources": ["simulated"], "crop": [32, 256]})
    ckpt = save_checkpoint(net, info, root / "gate.ckpt")
    return ckpt, export_checkpoint(ckpt, "onnx", root / "onnx", check_on=lab.path)


def test_onnx_gate_matches_the_checkpoint_on_the_other_real_scan(gated, lab):
    ckpt, result = gated
    assert result.card["parity"]["max_abs_diff"] <= PARITY_TOLERANCE
    net, info, kind = load_checkpoint(ckpt)
    module, multiple = exportable(net, kind, info)
    x = model_input(lab[1], kind, info, multiple)
    with torch.no_grad():
        eager = module(x).numpy()
    onnx = load_exported(result.out).model(x.numpy())  # the raw graph, normalised units
    assert np.abs(eager - onnx).max() <= PARITY_TOLERANCE


def test_runtime_depths_stay_within_their_lr_neighbours(gated, lab):
    _, result = gated
    model = load_exported(result.out)
    frame = lab[1]
    lr = frame.range[::2, ::2].copy()  # a coarser scan of the same sensor, as a user has one
    valid = lr > 0
    up = model(lr, valid)
    assert up.shape == (2 * lr.shape[0], 2 * lr.shape[1])
    padded = np.pad(np.where(valid, lr, np.nan), 1, constant_values=np.nan)
    windows = np.stack([padded[i:i + lr.shape[0], j:j + lr.shape[1]]
                        for i in range(3) for j in range(3)])
    hi, lo = np.fmax.reduce(windows, 0), np.fmin.reduce(windows, 0)  # NaN: no neighbour
    hi, lo = (np.repeat(np.repeat(t, 2, 0), 2, 1) for t in (hi, lo))
    kept = np.repeat(np.repeat(valid, 2, 0), 2, 1)
    assert (up[~kept] == 0).all()  # no return under a low-resolution hole
    tol = 1e-4 * hi[kept]
    assert (up[kept] <= hi[kept] + tol).all() and (up[kept] >= lo[kept] - tol).all()
