"""Chamfer distance and flying-point share of super-resolved range images."""

from __future__ import annotations

import numpy as np
import torch

from lidarenh.data.store import channel_valid
from lidarenh.io.sources import open_recording
from lidarenh.nets.carn import upsample_image
from lidarenh.preprocess.degrade import degrade
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.training.cloud_metrics import cloud_scores, range_points, scan_cloud_scores
from tests.conftest import shared_path


def test_identical_shifted_and_flying_points():
    rng = np.random.default_rng(0)
    real = rng.uniform(-10, 10, (2000, 3))
    assert cloud_scores(real, real) == {"chamfer_m": 0.0, "flying": 0.0, "points": 2000}
    shifted = cloud_scores(real + [0.03, 0, 0], real)
    assert abs(shifted["chamfer_m"] - 0.03) < 0.005 and shifted["flying"] == 0.0
    # two walls at x = 10 and x = 20 m; predicted points half of them on the walls, half at 15 m
    grid = np.stack(np.meshgrid(np.linspace(-2, 2, 41), np.linspace(-2, 2, 41)), -1).reshape(-1, 2)
    walls = np.concatenate([np.c_[np.full(len(grid), x), grid] for x in (10.0, 20.0)])
    between = np.c_[np.full(len(grid), 15.0), grid]
    scores = cloud_scores(np.concatenate([walls[: len(grid)], between]), walls)
    assert abs(scores["flying"] - 0.5) < 1e-9
    empty = cloud_scores(np.zeros((0, 3)), walls)
    assert np.isnan(empty["chamfer_m"]) and empty["points"] == 0


def test_range_points_are_the_sensor_xyz_with_beam_offset():
    geometry = SensorGeometry.from_model("os1-64", columns=512)
    assert geometry.beam_origin_m > 0.01
    rng = np.full((64, 512), 7.5, np.float32)
    rng[:10] = 0
    pts = range_points(rng, np.ones_like(rng, bool), geometry)
    expect = geometry.xyz(rng)[10:].reshape(-1, 3)
    np.testing.assert_allclose(pts, expect, atol=1e-5)
    # a top-left crop (as crop_to_multiple makes) uses the crop's own rays
    np.testing.assert_allclose(range_points(rng[:32, :500], rng[:32, :500] > 0, geometry),
                               geometry.xyz(rng)[10:32, :500].reshape(-1, 3), atol=1e-5)


def test_bicubic_makes_more_flying_points_than_nearest_on_a_real_scan():
    frame = open_recording(shared_path("bags/os1-128-city-3scans.bag"))[2]
    hr = torch.from_numpy(frame.range)
    valid = torch.from_numpy(channel_valid(frame, "range"))
    lr, lr_mask = degrade((hr * valid)[None, None], valid[None, None], 2, "area")
    keep = (upsample_image(lr_mask.float(), 2, "nearest")[0, 0] > 0.5).numpy()
    scores = {
        m: scan_cloud_scores(upsample_image(lr, 2, m)[0, 0].numpy(), keep, frame.range,
                             valid.numpy(), frame.geometry)
        for m in ("nearest", "bicubic")
    }
    truth = scan_cloud_scores(frame.range, valid.numpy(), frame.range, valid.numpy(),
                              frame.geometry)
    assert truth["chamfer_m"] == 0.0 and truth["flying"] == 0.0
    # bicubic interpolates across depth edges (and rings): more points in the air
    assert scores["bicubic"]["flying"] > scores["nearest"]["flying"] > 0.05
    assert scores["bicubic"]["chamfer_m"] > scores["nearest"]["chamfer_m"] > 0.05
