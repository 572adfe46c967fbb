"""The camera CARN-M on CARNM: the published weights renamed into lidarenh's CARN-M give the
outputs of the reference-layout copy (lidarenh.nets.carn_div2k) on real lidar images."""

from __future__ import annotations

import pytest
import torch

from lidarenh.checkpoint import read_checkpoint
from lidarenh.io.sources import open_recording
from lidarenh.nets import carn_div2k
from lidarenh.nets.paper_domain import CameraCARNM, camera_checkpoint
from lidarenh.preprocess.normalize import normalize
from tests.conftest import WEIGHTS, shared_path

LAB = "bags/os0-128-lab-2scans"


@pytest.mark.slow
def test_camera_carnm_on_carnm_equals_the_reference_layout_on_a_real_scan():
    state = read_checkpoint(shared_path("carn_m-div2k.pth", WEIGHTS))
    old = carn_div2k.CameraCARNM()
    old.load_state_dict(carn_div2k.reference_checkpoint(state)["state_dict"])
    new = CameraCARNM()
    new.load_state_dict(camera_checkpoint(state)["state_dict"])
    frame = open_recording(shared_path(LAB))[1]
    signal = torch.from_numpy(frame.channel("signal"))[None, None]  # (1, 1, 128, 1024) photons
    x = normalize(signal, "log1p", 8192.0)
    with torch.inference_mode():
        a, b = old.eval()(x), new.eval()(x)
    diff = (a - b).abs().max().item()
    print(f"camera CARN-M old vs new on {LAB}:1 {tuple(x.shape)}: max |diff| {diff:.3g}, "
          f"max |out| {a.abs().max().item():.3g}")
    assert a.shape == (1, 1, 256, 2048)
    assert torch.allclose(a, b, rtol=0, atol=1e-6)
