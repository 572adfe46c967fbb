"""DownstreamScore scores a network being trained with the real pipeline on a real recording."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
import torch

from lidarenh.nets.carn import CARN
from lidarenh.training.downstream import DownstreamScore
from tests.conftest import shared_path


@pytest.mark.slow
def test_downstream_score_of_an_sr_module_in_training():
    pcap = shared_path("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap")  # 3 scans + KITTI poses
    torch.manual_seed(0)
    module = SimpleNamespace(
        net=CARN(in_channels=1, features=8, scale=2, skip="bicubic"),
        hparams={
            "channel": "range",
            "scale": 2,
            "normalization": {"channel": "range", "transform": "linear", "scale": 100.0},
        },
    )
    callback = DownstreamScore(str(pcap), combos={"rng_rng2r": ["rng", "rng_2r"]})
    scores = callback.score(module)
    assert set(scores) >= {"ape_trans_rmse", "ape_rot_mean", "points_per_frame", "repeatability"}
    assert math.isfinite(scores["ape_trans_rmse"]) and scores["ape_trans_rmse"] < 1.0
    assert 0.0 < scores["repeatability"] <= 1.0
