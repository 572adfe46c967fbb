"""The same real scans read from Ouster pcap/osf and from ROS bags give the same frames.

os1-128-city-3scans.bag (ROS1, TIERS layout, staggered, geometry estimated from the data) holds
the three scans of the OS1-128 pcap; os0-128-lab-2scans (ROS2, ouster-ros layout, metadata
topic) holds the two complete scans of the OS0-128 osf. Scans are paired by stamp: the bags'
header stamps are the first column timestamps the Ouster reader uses as stamp_ns.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from lidarenh.io.bags.read import open_bag
from lidarenh.io.ouster.pcap_osf import open_ouster
from tests.conftest import shared_path

PAIRS = {
    "city": ("bags/os1-128-city-3scans.bag", "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap", 3),
    "lab": ("bags/os0-128-lab-2scans", "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf", 2),
}


@cache  # each recording is read once for the whole module
def _paired(name):
    bag_name, ouster_name, count = PAIRS[name]
    bag, native = open_bag(shared_path(bag_name)), open_ouster(shared_path(ouster_name))
    assert len(bag) == len(native) == count
    stamps = list(native.stamps_ns)
    pairs = [(frame, native[stamps.index(frame.stamp_ns)]) for frame in bag]
    return bag, native, pairs


@pytest.mark.parametrize("name", sorted(PAIRS))
def test_bag_and_native_recording_give_the_same_frames(name):
    bag, native, pairs = _paired(name)
    assert [b.stamp_ns for b, _ in pairs] == list(native.stamps_ns)
    for from_bag, from_native in pairs:
        valid = from_native.valid
        np.testing.assert_array_equal(from_bag.valid, valid)
        assert np.abs(from_bag.range - from_native.range).max() < 0.5e-3  # to the mm
        # our xyz (geometry from the native metadata) against the bag's own points
        err = np.linalg.norm(from_bag.xyz[valid] - from_native.xyz[valid], axis=1)
        assert err.max() < 0.01
        assert from_bag.channels_present() == from_native.channels_present()
        for channel in from_native.channels_present()[1:]:
            np.testing.assert_array_equal(from_bag.channel(channel), from_native.channel(channel))
        np.testing.assert_allclose(from_bag.timestamps, from_native.timestamps, atol=1e-9)


def test_city_bag_misses_signal_like_the_low_bandwidth_pcap():
    _, _, pairs = _paired("city")
    for from_bag, from_native in pairs:
        assert from_bag.signal is None and from_native.signal is None


def test_lab_bag_metadata_topic_gives_the_osf_geometry():
    bag, native, _ = _paired("lab")
    for name in ("beam_altitude_deg", "beam_azimuth_deg", "pixel_shift_by_row"):
        np.testing.assert_array_equal(getattr(bag.geometry, name), getattr(native.geometry, name))
    np.testing.assert_allclose(bag.geometry.beam_to_lidar, native.geometry.beam_to_lidar)
    np.testing.assert_allclose(bag.geometry.lidar_to_sensor, native.geometry.lidar_to_sensor)


def test_kitti_side_poses_match_the_city_bag_ground_truth():
    bag, native, _ = _paired("city")
    assert bag.ground_truth is not None and native.ground_truth is not None
    np.testing.assert_array_equal(bag.ground_truth.stamps_ns, native.ground_truth.stamps_ns)
    np.testing.assert_allclose(bag.ground_truth.poses, native.ground_truth.poses, atol=1e-6)
