"""`lidarenh upsample --format pcd|npz|bag`: denser clouds that stay on their surfaces."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from lidarenh.cli import main
from lidarenh.io.bags.write import BagWriter
from lidarenh.io.clouds.pcd import read_pcd
from lidarenh.io.sources import open_recording
from lidarenh.sensor.geometry import SensorGeometry
from tests.conftest import shared_path

ROOT = Path(__file__).resolve().parents[2]
REFERENCE_X2 = ROOT / "checkpoints/reference/sr-range-x2.ckpt"
WALL_X_M = 6.0


def write_wall_bag(path: Path) -> SensorGeometry:
    """A ROS2 ouster-ros bag of 1 scan of an OS1-128 (beam-origin offset 15.8 mm, staggered)
    facing a 12 m x 5 m wall at x = 6 m; range in whole millimetres as the driver writes."""
    g = SensorGeometry.from_model("os1-128", columns=1024)
    o, d = g.ray_origins(), g.ray_directions()
    t = (WALL_X_M - o[..., 0]) / np.where(d[..., 0] > 0.3, d[..., 0], np.nan)
    hit = o + d * t[..., None]
    on = np.isfinite(t) & (np.abs(hit[..., 1]) < 6) & (np.abs(hit[..., 2]) < 2.5)
    range_mm = np.where(on, np.rint((np.nan_to_num(t) + g.beam_origin_m) * 1000), 0)
    range_mm = range_mm.astype(np.uint32)
    shape = range_mm.shape
    scan = {
        "range_mm": range_mm, "xyz": g.xyz(range_mm / 1000.0),
        "signal": np.full(shape, 100, np.float32), "reflectivity": np.full(shape, 50, np.uint16),
        "near_ir": np.full(shape, 10, np.uint16),
        # each pixel's measurement-column time, as the driver stamps it (readers use it to
        # tell a destaggered cloud from a staggered one)
        "t_ns": np.rint(g.measurement_columns() * 1e8 / g.W).astype(np.uint32),
    }
    with BagWriter(path, "ouster-ros", g) as writer:
        writer.write_scan(10**9, scan, np.eye(4))
    return g


@pytest.mark.slow
def test_simulated_wall_stays_planar(tmp_path):
    bag = tmp_path / "wall"
    write_wall_bag(bag)
    native = open_recording(bag)[0]
    out = tmp_path / "out"
    assert main(["upsample", str(REFERENCE_X2), str(bag), "--out", str(out),
                 "--format", "npz"]) == 0
    with np.load(out / "wall_range_x2_npz" / "wall_00000_range_x2.npz") as z:
        xyz, valid = z["xyz"], z["valid"]
    assert valid.sum() == 4 * native.valid.sum() > 100_000
    off = np.abs(xyz[..., 0] - WALL_X_M)
    # new points inside the wall (the native pixel and its 8 neighbours on it): within 1 cm of
    # the plane (the 15.8 mm beam-origin offset ignored would put them 1.6 cm off; an azimuth
    # or elevation off by a pixel, more)
    inside = np.ones_like(native.valid)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            inside &= np.roll(native.valid, (dr, dc), axis=(0, 1))
    inside = np.repeat(np.repeat(inside, 2, 0), 2, 1)
    assert inside.sum() > 0.9 * valid.sum()
    assert off[inside].max() < 0.01
    # on the wall's silhouette a new ray half a native pixel outside the last one: the planar
    # candidate extends the wall there (a convex combination of neighbours could only repeat
    # a neighbour's range: 1.2 cm off at 6-9 m with the convex reference); measured 2.6 mm
    assert off[valid].max() < 0.01
    # the PCD output holds the same points and opens as a recording of twice the rows/columns
    assert main(["upsample", str(REFERENCE_X2), str(bag), "--out", str(out),
                 "--format", "pcd"]) == 0
    cloud = read_pcd(next((out / "wall_range_x2_pcd").glob("*.pcd")))
    assert len(cloud) == valid.sum() and np.abs(cloud["x"] - WALL_X_M).max() < 0.01
    assert open_recording(out / "wall_range_x2_pcd")[0].valid.sum() > 0.97 * len(cloud)


@pytest.mark.slow
def test_city_bag_pcd_and_bag_read_back_with_4x_points_and_ground_truth(tmp_path):
    city = shared_path("bags/os1-128-city-3scans.bag")
    native = open_recording(city)
    out = tmp_path / "out"
    for fmt in ("pcd", "bag"):
        assert main(["upsample", str(REFERENCE_X2), str(city), "--out", str(out),
                     "--format", fmt]) == 0
        rec = open_recording(out / f"os1-128-city-3scans_range_x2_{fmt}")
        assert len(rec) == len(native) == 3
        for i in range(3):
            frame, before = rec[i], native[i]
            assert frame.shape == (256, 2048)
            ratio = frame.valid.sum() / before.valid.sum()
            assert 3.9 < ratio <= 4.0
            assert abs(frame.stamp_ns - before.stamp_ns) < 10**6
        np.testing.assert_allclose(rec.ground_truth.poses, native.ground_truth.poses, atol=1e-6)


@pytest.mark.slow
def test_npz_and_refusals(tmp_path, capsys):
    city = shared_path("bags/os1-128-city-3scans.bag")
    out = tmp_path / "out"
    assert main(["upsample", str(REFERENCE_X2), str(city), "--out", str(out), "--scan", "1",
                 "--format", "npz"]) == 0
    folder = out / "os1-128-city-3scans_range_x2_npz"
    with np.load(folder / "os1-128-city-3scans_00001_range_x2.npz") as z:
        assert z["xyz"].shape == (256, 2048, 3) and z["valid"].sum() > 400_000
        assert np.isfinite(z["pose"]).all()  # the input's ground truth at the scan stamp
        geometry = SensorGeometry.from_dict(json.loads(str(z["geometry"])))
        np.testing.assert_allclose(geometry.xyz(z["range"]), z["xyz"], atol=1e-4)
    with pytest.raises(SystemExit) as exc:
        main(["upsample", str(REFERENCE_X2), str(city), "--out", str(out), "--format", "las"])
    assert exc.value.code == 2
    ckpt = torch.load(REFERENCE_X2, weights_only=True)
    ckpt["lidarenh"]["channel"] = "near_ir"
    torch.save(ckpt, tmp_path / "near_ir.ckpt")
    assert main(["upsample", str(tmp_path / "near_ir.ckpt"), str(city), "--out", str(out),
                 "--format", "pcd"]) == 2
    assert "needs a range model" in capsys.readouterr().err
