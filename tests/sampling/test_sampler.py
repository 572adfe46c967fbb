"""Sampler: keypoint pixels map to the points of those pixels; combos unite per-kind points."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.sampling.combos import Combination
from lidarenh.sampling.enhance import Enhancer
from lidarenh.sampling.keypoints import make_detector
from lidarenh.sampling.neighbourhood import PriorWork, neighbourhood_pixels
from lidarenh.sampling.sampler import KeypointSampler, native_pixels, points_of
from tests.conftest import shared_path


@pytest.mark.parametrize(
    "bag, kinds",
    [
        ("bags/os1-128-city-3scans.bag", ("rng",)),  # staggered cloud, no signal channel
        ("bags/os0-128-lab-2scans", ("rng", "sig")),
    ],  # destaggered cloud
)
def test_keypoint_pixel_maps_to_the_point_with_that_pixels_range(bag, kinds):
    from lidarenh.io.bags.read import open_bag

    rec = open_bag(shared_path(bag))
    combo = Combination("c", kinds)
    sampler = KeypointSampler(
        make_detector("orb", max_keypoints=400),
        [combo],
        [PriorWork("3_3", 3, 3)] if "sig" in kinds else [],
    )
    enhancer = Enhancer()
    for i in range(2):
        frame = rec[i]
        samples = sampler(enhancer(frame, sampler.kinds()), frame)
        union = []
        for kind in kinds:
            feats = sampler.features[kind]
            rows, cols = native_pixels(
                feats["keypoints"][feats["tracked"]], feats["image_shape"], frame.shape
            )
            idx = frame.point_index[rows, cols]
            hit = idx >= 0
            assert hit.all()  # keypoints without a return were dropped before matching
            cloud_range_m = frame.points["range"][idx[hit]].astype(np.float64) * 1e-3
            np.testing.assert_allclose(cloud_range_m, frame.range[rows[hit], cols[hit]], atol=4e-3)
            union.append(idx[hit])
        sample = samples["c"]
        assert np.array_equal(sample.indices, np.unique(np.concatenate(union)))
        xyz, t = points_of(frame, sample.indices)
        # the point's own xyz lies at its pixel's range from the sensor (beam offset < 3 cm)
        pix_range = frame.points["range"][sample.indices] * 1e-3
        assert np.abs(np.linalg.norm(xyz, axis=1) - pix_range).max() < 0.05
        assert t.min() >= 0.0 and t.max() <= 1.0
        if i == 1:
            assert 0 < len(sample.indices) < 0.03 * frame.valid.sum()  # tracked only, <= 3 %


def test_super_resolved_keypoints_map_to_the_containing_native_pixel():
    kp = np.array([[0.0, 0.0], [1.4, 1.4], [2.0, 3.0], [2047.4, 255.0], [-0.6, 0.0]])
    rows, cols = native_pixels(kp, (256, 2048), (128, 1024))
    assert rows.tolist() == [0, 0, 1, 127, 0]
    assert cols.tolist() == [0, 0, 1, 1023, 1023]  # -0.6 wraps to the last column


def test_neighbourhood_wraps_in_azimuth_and_clips_rows():
    rows, cols = neighbourhood_pixels(np.array([0]), np.array([0]), 4, (10, 100))
    assert set(rows.tolist()) == {0, 1}  # rows -2, -1 clipped to 0
    assert set(cols.tolist()) == {98, 99, 0, 1}
    assert len(rows) == 16


def test_the_sampler_takes_both_layers_of_an_unorganized_clouds_pixel():
    from lidarenh.io.clouds.to_frame import unorganized_frame
    from lidarenh.io.sampled import sampled_points
    from lidarenh.sampling.sampler import pixel_point_indices

    # one ring of 64 points around the sensor at 10 m, and 8 more 5 m farther in the same
    # directions (a compensated sweep's two moments): one pixel, two returns
    azimuth = np.radians(np.arange(64) * 360 / 64)
    ranges = np.r_[np.full(64, 10.0), np.full(8, 15.0)]
    azimuth = np.r_[azimuth, azimuth[:8]]
    cloud = np.zeros(72, [("x", "f4"), ("y", "f4"), ("z", "f4"), ("ring", "u2")])
    cloud["x"], cloud["y"] = ranges * np.cos(azimuth), ranges * np.sin(azimuth)
    frame = unorganized_frame(cloud, columns=64, stamp_ns=0).validate()
    assert (frame.point_index >= 0).sum() == 64 and (frame.second_index >= 0).sum() == 8
    rows, cols = np.nonzero(frame.second_index >= 0)
    assert np.all(frame.range[rows, cols] == 10.0)  # the image shows the nearer
    under = pixel_point_indices(frame, rows, cols)
    assert np.array_equal(under, np.r_[np.arange(8), np.arange(64, 72)])
    xyz, t = points_of(frame, under)
    np.testing.assert_allclose(np.linalg.norm(xyz, axis=1), ranges[under], rtol=1e-6)
    assert np.array_equal(frame.on_pixels(), np.arange(72))
    # a second-layer point is written from its own pixel (ring = row)
    assert np.array_equal(sampled_points(frame, under)["x"], cloud["x"][under])
