"""ROS bag reader on the real recordings in ../shared/data/bags (skipped without them)."""

from __future__ import annotations

import json
from contextlib import closing

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from lidarenh.io.bags.pointcloud2 import cloud_to_array
from lidarenh.io.bags.read import decode_mono, open_bag
from lidarenh.sensor import stagger
from lidarenh.sensor.geometry import SensorGeometry
from tests.conftest import shared_path

CITY = "bags/os1-128-city-3scans.bag"
LAB = "bags/os0-128-lab-2scans"


def _messages(path, topic):
    """Deserialized messages of `topic`, straight from rosbags (the reference)."""
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]


@pytest.fixture(scope="module")
def city():
    path = shared_path(CITY)
    with closing(open_bag(path)) as rec:
        yield path, rec, list(rec)


@pytest.fixture(scope="module")
def lab():
    path = shared_path(LAB)
    with closing(open_bag(path)) as rec:
        yield path, rec, list(rec)


def test_city_frames_and_channels(city):
    _, rec, frames = city
    assert rec.layout == "tiers" and rec.topic == "/os_cloud_node/points"
    assert len(rec) == len(frames) == 3
    for frame in frames:
        frame.validate()
        assert frame.shape == (128, 1024)
        assert frame.channels_present() == ["range", "near_ir", "reflectivity"]
        assert frame.signal is None
    info = rec.describe()
    assert info["channels_absent"] == ["signal"]
    assert info["stagger"].startswith("24,16,8,0 repeating")


def test_city_stagger_estimated_from_data(city):
    path, rec, _ = city
    assert rec.geometry.pixel_shift_by_row.tolist() == [24, 16, 8, 0] * 32
    # Both estimators agree: from the point azimuths alone and from the range image.
    msg = _messages(path, "/os_cloud_node/points")[0]
    cloud = cloud_to_array(msg)
    xyz = np.stack([cloud["x"], cloud["y"], cloud["z"]], -1)
    shift = stagger.estimate_pixel_shift(xyz, cloud["range"] > 0)
    assert shift.tolist() == [24, 16, 8, 0] * 32
    assert rec.geometry.model == "OS-1-128"


def test_city_pixels_map_to_their_source_points(city):
    path, rec, frames = city
    images = _messages(path, "/img_node/range_image")
    w, shift = 1024, rec.geometry.pixel_shift_by_row
    rows, cols = np.mgrid[0:128, 0:w]
    for frame, image in zip(frames, images, strict=True):
        valid = frame.valid
        assert 0.7 < valid.mean() < 0.9
        idx = frame.point_index[valid]
        points = frame.points
        # The data README's fact: pixel (r, c) is point r*W + (c + W - shift[r]) % W.
        expected = rows * w + (cols + w - shift[:, None]) % w
        np.testing.assert_array_equal(idx, expected[valid])
        assert (frame.point_index[~valid] == -1).all()
        np.testing.assert_allclose(points["range"][idx] * 1e-3, frame.range[valid], atol=1e-3)
        image_m = decode_mono(image) * 4e-3
        assert np.abs(image_m[valid] - frame.range[valid]).max() <= 4e-3
        source_xyz = np.stack([points[n][idx] for n in "xyz"], -1)
        np.testing.assert_array_equal(frame.xyz[valid], source_xyz)


def test_city_ground_truth_and_stamps(city):
    path, rec, frames = city
    truth = rec.ground_truth
    assert truth is not None and len(truth) == 3
    assert truth.frame == "/vrpn_client_node/optitest/pose"
    stamps = [f.stamp_ns for f in frames]
    headers = [m.header.stamp for m in _messages(path, "/os_cloud_node/points")]
    assert stamps == [h.sec * 1_000_000_000 + h.nanosec for h in headers]
    # one pose per scan, the first at the origin, about 0.25 m apart along x
    np.testing.assert_allclose(truth.at(stamps)[:, 0, 3], [0.0, 0.245, 0.498], atol=0.01)


def test_city_timestamps_per_measurement_column(city):
    _, _, frames = city
    t = frames[0].timestamps
    assert t[0] == 0.0 and np.all(np.diff(t) > 0) and 0.099 < t[-1] < 0.1


def test_city_random_access_matches_iteration(city):
    _, rec, frames = city
    for i in (2, 0, -2):
        frame = rec[i]
        assert frame.index == i % 3
        np.testing.assert_array_equal(frame.range, frames[i].range)
    with pytest.raises(IndexError):
        rec[3]


def test_city_geometry_estimate_matches_the_sensor_metadata(city):
    """The estimated geometry equals the pcap's JSON of the same sensor, and makes its xyz."""
    _, rec, frames = city
    meta = SensorGeometry.from_metadata(shared_path("ouster/OS-1-128_v2.3.0_1024x10.json"))
    geo = rec.geometry
    np.testing.assert_allclose(geo.beam_altitude_deg, meta.beam_altitude_deg, atol=1e-3)
    np.testing.assert_allclose(geo.beam_azimuth_deg, meta.beam_azimuth_deg, atol=1e-3)
    np.testing.assert_array_equal(geo.pixel_shift_by_row, meta.pixel_shift_by_row)
    frame = frames[0]
    err = np.linalg.norm(geo.xyz(frame.range) - frame.xyz, axis=-1)[frame.valid]
    assert err.max() < 0.01


def test_lab_ros2_ouster_ros_layout(lab):
    path, rec, frames = lab
    assert rec.format == "ROS2 bag" and rec.layout == "ouster-ros"
    assert len(frames) == 2
    meta = json.loads(_messages(path, "/ouster/metadata")[0].data)
    shifts = meta["lidar_data_format"]["pixel_shift_by_row"]
    assert rec.geometry.pixel_shift_by_row.tolist() == shifts
    assert "/ouster/metadata" in rec.geometry.source
    w = rec.geometry.W
    for frame in frames:
        frame.validate()
        assert frame.channels_present() == ["range", "signal", "near_ir", "reflectivity"]
        valid = frame.valid
        r, c = np.nonzero(valid)
        np.testing.assert_array_equal(frame.point_index[valid], r * w + c)
        points = frame.points
        np.testing.assert_array_equal(frame.signal[valid], points["intensity"][r * w + c])
        np.testing.assert_allclose(points["range"][r * w + c] * 1e-3, frame.range[valid])


def test_lab_geometry_xyz_agrees_with_the_bag(lab):
    _, rec, frames = lab
    for frame in frames:
        err = np.linalg.norm(rec.geometry.xyz(frame.range) - frame.xyz, axis=-1)[frame.valid]
        assert err.max() < 0.01


def test_lab_random_access_matches_iteration(lab):
    _, rec, frames = lab
    for i in (1, 0):
        np.testing.assert_array_equal(rec[i].signal, frames[i].signal)
        assert rec[i].stamp_ns == frames[i].stamp_ns


def test_lab_timestamps_from_t_field(lab):
    _, _, frames = lab
    t = frames[0].timestamps
    assert t.shape == (1024,) and t[0] == 0.0 and np.all(np.diff(t) > 0)


def test_recording_pickles_for_dataloader_workers(city):
    import pickle

    _, rec, frames = city
    clone = pickle.loads(pickle.dumps(rec))
    try:
        np.testing.assert_array_equal(clone[1].range, frames[1].range)
        assert clone.geometry.pixel_shift_by_row.tolist() == [24, 16, 8, 0] * 32
    finally:
        clone.close()
