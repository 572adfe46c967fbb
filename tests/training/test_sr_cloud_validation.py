"""SRModule validation logs point-cloud scores (val/chamfer*, val/flying*) for range scans."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.data.store import channel_valid
from lidarenh.io.sources import open_recording
from lidarenh.nets.edge_sr import EdgeSR
from lidarenh.preprocess.degrade import degrade
from lidarenh.training.sr import SRModule
from tests.conftest import shared_path


@pytest.mark.slow
def test_validation_cloud_metrics_on_a_real_scan():
    frame = open_recording(shared_path("bags/os1-128-city-3scans.bag"))[2]
    module = SRModule(EdgeSR(features=8, residual=0.0)).eval()
    module._geometries["city"] = frame.geometry  # as the datamodule's store would give it
    hr = torch.from_numpy(frame.range)[None, None]
    valid = torch.from_numpy(channel_valid(frame, "range"))[None, None]
    lr, lr_mask = degrade(hr * valid, valid, 2, "area")
    batch = {"lr": module.norm(lr, lr_mask), "hr": module.norm(hr, valid), "lr_mask": lr_mask,
             "hr_mask": valid, "recording": ["city"]}
    with torch.no_grad():
        module._evaluate(batch, 1, "val")
    metrics = {k: float(m.compute()) for k, m in module.metrics["val"].items()
               if k.startswith(("chamfer", "flying"))}
    assert set(metrics) == {f"{n}{s}" for n in ("chamfer", "flying")
                            for s in ("", "_bicubic", "_nearest")}
    assert all(np.isfinite(v) and v > 0 for v in metrics.values())
    # the untrained EdgeSR is bilinear that skips holes: fewer points in the air than bicubic
    assert metrics["flying"] < metrics["flying_bicubic"]
    # a recording without a known geometry (e.g. an image folder) adds nothing
    module._geometries["images"] = None
    before = module.metrics["val"]["flying"].update_count
    batch["recording"] = ["images"]
    with torch.no_grad():
        module._evaluate(batch, 1, "val")
    assert module.metrics["val"]["flying"].update_count == before
