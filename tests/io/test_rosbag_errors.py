"""Bad bags: each raises LidarEnhError with one sentence naming the file, never a rosbags error."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from lidarenh.errors import LidarEnhError
from lidarenh.io.bags.read import open_bag
from tests.conftest import shared_path

CITY = "bags/os1-128-city-3scans.bag"


def write_bag_without_clouds(path):
    """A real ROS1 bag with a String and a PoseStamped topic, no PointCloud2."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types = store.types
    stamp = types["builtin_interfaces/msg/Time"](sec=5, nanosec=0)
    header = types["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id="map")
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=1.0, y=2.0, z=0.0),
        orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    messages = [
        ("/chatter", "std_msgs/msg/String", types["std_msgs/msg/String"](data="hello")),
        ("/robot/pose", "geometry_msgs/msg/PoseStamped",
         types["geometry_msgs/msg/PoseStamped"](header=header, pose=pose)),
    ]
    with Writer(path) as writer:
        for topic, msgtype, msg in messages:
            conn = writer.add_connection(topic, msgtype, typestore=store)
            writer.write(conn, 5_000_000_000, store.serialize_ros1(msg, msgtype))
    return path


def _sentence(excinfo, path) -> str:
    message = str(excinfo.value)
    assert type(excinfo.value).__module__.startswith("lidarenh")
    assert str(path) in message
    assert "\n" not in message and "Traceback" not in message
    assert message.count(". ") == 0  # one sentence
    return message


def test_truncated_bag(tmp_path):
    source = shared_path(CITY)
    path = tmp_path / "half.bag"
    data = source.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path)
    assert "truncated" in _sentence(excinfo, path)


def test_random_bytes_named_bag(tmp_path):
    path = tmp_path / "noise.bag"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path)
    assert "ROS1 bag header" in _sentence(excinfo, path)


def test_empty_file(tmp_path):
    path = tmp_path / "empty.bag"
    path.write_bytes(b"")
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path)
    assert "empty file" in _sentence(excinfo, path)


def test_bag_without_point_cloud_lists_its_topics(tmp_path):
    path = write_bag_without_clouds(tmp_path / "poses.bag")
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path)
    message = _sentence(excinfo, path)
    assert "PointCloud2" in message
    assert "/chatter (std_msgs/msg/String)" in message
    assert "/robot/pose (geometry_msgs/msg/PoseStamped)" in message


def test_missing_path(tmp_path):
    path = tmp_path / "nowhere.bag"
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path)
    assert "no such file" in _sentence(excinfo, path)


def test_folder_without_metadata(tmp_path):
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(tmp_path)
    assert "metadata.yaml" in _sentence(excinfo, tmp_path)


def test_topic_that_does_not_exist(tmp_path):
    path = shared_path(CITY)
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path, topic="/ouster/points")
    message = _sentence(excinfo, path)
    assert "/ouster/points" in message and "/os_cloud_node/points" in message


def test_topic_of_the_wrong_type(tmp_path):
    path = shared_path(CITY)
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path, topic="/img_node/range_image")
    assert "sensor_msgs/msg/Image" in _sentence(excinfo, path)


def test_damaged_ros2_database(tmp_path):
    source = shared_path("bags/os0-128-lab-2scans")
    folder = tmp_path / "lab"
    shutil.copytree(source, folder)
    db = folder / "os0-128-lab-2scans.db3"
    db.chmod(0o644)
    db.write_bytes(b"SQLite format 3\x00" + bytes(4000))
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(folder)
    _sentence(excinfo, folder)


def test_ground_truth_topic_that_does_not_exist(tmp_path):
    path = shared_path(CITY)
    rec = open_bag(path, gt_topic="/mocap/pose")
    with pytest.raises(LidarEnhError) as excinfo:
        rec.ground_truth  # noqa: B018 - read on first use
    assert "/vrpn_client_node/optitest/pose" in _sentence(excinfo, path)
    rec.close()


def test_unknown_layout(tmp_path):
    path = shared_path(CITY)
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(path, layout="velodyne")
    assert "'velodyne'" in _sentence(excinfo, path)


def test_forced_layout_is_obeyed(tmp_path):
    """The staggered city cloud read as destaggered: its columns are taken as pixels."""
    path = shared_path(CITY)
    with open_bag(path, layout="ouster-ros") as rec:
        frame = rec[0]
        valid = frame.valid
        rows, cols = np.nonzero(valid)
        np.testing.assert_array_equal(frame.point_index[valid], rows * 1024 + cols)
