"""The bag writers and the reader across rosbags releases (0.9 to 0.11 differ in the ROS2
Writer's `version` argument and in how AnyReader says it is open).

Run these with another rosbags on PYTHONPATH to check a release, e.g.
``pip install --no-deps --target /tmp/rb rosbags==0.11.9 apsw backports.zstd``.
"""

from __future__ import annotations

import warnings

import numpy as np
from ruamel.yaml import YAML

from lidarenh.io.bags.anyreader import reader_is_open
from lidarenh.io.bags.read import open_bag
from lidarenh.io.bags.write import BagWriter
from lidarenh.io.sampled import KEYPOINT_DTYPE, SampledBagWriter
from lidarenh.sensor.geometry import SensorGeometry

STAMPS = (1_700_000_000_000_000_000, 1_700_000_000_100_000_000)


def _bag_format(folder) -> int:
    """The rosbag2 format version a ROS2 bag folder's metadata.yaml declares."""
    meta = YAML(typ="safe").load((folder / "metadata.yaml").read_text())
    return int(meta["rosbag2_bagfile_information"]["version"])


def _warnings(caught) -> list[str]:
    """Messages of the caught warnings (rosbags 0.10 warns about a Writer without `version`,
    pointing at whichever caller made it, so none is filtered out)."""
    return [f"{w.category.__name__}: {w.message}" for w in caught]


def _scan(geometry: SensorGeometry, stamp_index: int) -> dict:
    """A destaggered scan of a sphere of radius 5 + stamp_index m, every pixel a return."""
    h, w = geometry.H, geometry.W
    range_m = np.full((h, w), 5.0 + stamp_index, dtype=np.float32)
    column_ns = np.arange(w, dtype=np.uint32) * np.uint32(100_000_000 // w)
    return {
        "range_mm": np.round(range_m * 1000).astype(np.uint32),
        "xyz": geometry.xyz(range_m).astype(np.float32),
        "signal": np.full((h, w), 100.0, dtype=np.float32),
        "reflectivity": np.full((h, w), 7, dtype=np.uint16),
        "near_ir": np.full((h, w), 30, dtype=np.uint16),
        "t_ns": column_ns[geometry.measurement_columns()],
    }


def test_simulator_ros2_bag_is_format_8_on_any_rosbags(tmp_path):
    """BagWriter asks every rosbags release for the format 0.9 writes (8), without the
    deprecation warning 0.10 gives a Writer called without `version`; the bag reads back."""
    geometry = SensorGeometry.from_model("os1-32", columns=512)
    folder = tmp_path / "sim_ros2"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with BagWriter(folder, "ouster-ros", geometry) as writer:
            for i, stamp in enumerate(STAMPS):
                writer.write_scan(stamp, _scan(geometry, i), np.eye(4))
    assert _warnings(caught) == []
    assert _bag_format(folder) == 8
    with open_bag(folder) as rec:
        assert len(rec) == 2
        np.testing.assert_allclose(rec[1].range, 6.0, atol=1e-3)
        assert rec[1].stamp_ns == STAMPS[1]


def test_sampled_ros2_bag_is_format_8_on_any_rosbags(tmp_path):
    """SampledBagWriter's ROS2 output: same format version, no warnings, clouds read back."""
    folder = tmp_path / "sampled_ros2"
    # kept points of a small scan: 64 azimuths on 4 rings (-6, -2, 2, 6 deg) at 5 m
    azimuth, elevation = np.meshgrid(np.linspace(-np.pi, np.pi, 64, endpoint=False),
                                     np.radians([-6.0, -2.0, 2.0, 6.0]))
    cloud = np.zeros(azimuth.size, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    cloud["x"] = (5 * np.cos(elevation) * np.cos(azimuth)).ravel()
    cloud["y"] = (5 * np.cos(elevation) * np.sin(azimuth)).ravel()
    cloud["z"] = (5 * np.sin(elevation)).ravel()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with SampledBagWriter(folder, cloud_topic="/ouster/points", gt_topic=None,
                              info={"test": True}) as writer:
            writer.write_scan(STAMPS[0], cloud, np.zeros(0, dtype=KEYPOINT_DTYPE))
    assert _warnings(caught) == []
    assert _bag_format(folder) == 8
    with open_bag(folder, layout="unorganized", columns=64) as rec:
        assert len(rec) == 1
        assert rec.topic == "/ouster/points"


def test_recording_closes_once_and_twice(tmp_path):
    """close() knows whether the reader is open on every rosbags release (0.11.9 dropped
    AnyReader.isopen), so closing twice is harmless."""
    geometry = SensorGeometry.from_model("os1-32", columns=512)
    folder = tmp_path / "sim_ros2"
    with BagWriter(folder, "ouster-ros", geometry) as writer:
        writer.write_scan(STAMPS[0], _scan(geometry, 0), np.eye(4))
    rec = open_bag(folder)
    reader = rec._reader
    assert reader_is_open(reader)
    rec.close()
    assert not reader_is_open(reader)
    rec.close()
