"""Bags written in the test from the real city scans: unorganized clouds, odometry and TF
ground truth, and the TIERS layout as older drivers wrote it."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from lidarenh.errors import LidarEnhError
from lidarenh.io.bags.pointcloud2 import cloud_to_array
from lidarenh.io.bags.read import open_bag
from tests.conftest import shared_path

STORE = get_typestore(Stores.ROS1_NOETIC)
# Noetic's store lacks tf2_msgs: register TFMessage from its message definition.
STORE.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                  "tf2_msgs/msg/TFMessage"))
T = STORE.types
FIELDS = [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 16, 7), ("ring", 20, 4),
          ("time", 24, 7)]
POINT = np.dtype({"names": [f[0] for f in FIELDS], "formats": ["<f4"] * 4 + ["<u2", "<f4"],
                  "offsets": [f[1] for f in FIELDS], "itemsize": 32})


def _header(ns: int, frame: str = "lidar"):
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
    return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)


def _cloud_msg(points: np.ndarray, ns: int):
    fields = [T["sensor_msgs/msg/PointField"](name=n, offset=o, datatype=d, count=1)
              for n, o, d in FIELDS]
    return T["sensor_msgs/msg/PointCloud2"](
        header=_header(ns), height=1, width=len(points), fields=fields, is_bigendian=False,
        point_step=POINT.itemsize, row_step=POINT.itemsize * len(points),
        data=np.frombuffer(points.tobytes(), np.uint8), is_dense=True,
    )


def _transform(ns, parent, child, x):
    return T["geometry_msgs/msg/TransformStamped"](
        header=_header(ns, parent), child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=x, y=0.0, z=0.0),
            rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
    )


def _odometry(ns, x):
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
    still = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    return T["nav_msgs/msg/Odometry"](
        header=_header(ns, "odom"), child_frame_id="base",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=still, angular=still),
            covariance=np.zeros(36)),
    )


@pytest.fixture(scope="module")
def velodyne_like_bag(tmp_path_factory):
    """The city scans as shuffled unorganized x y z intensity ring time clouds, plus /odom, /tf."""
    path = tmp_path_factory.mktemp("bags") / "unorganized.bag"
    rng = np.random.default_rng(1)
    with AnyReader([shared_path("bags/os1-128-city-3scans.bag")]) as reader:
        conns = [c for c in reader.connections if c.topic == "/os_cloud_node/points"]
        clouds = [cloud_to_array(reader.deserialize(raw, c.msgtype))
                  for c, _, raw in reader.messages(conns)]
    with Writer(path) as writer:
        c_pts = writer.add_connection("/velodyne_points", "sensor_msgs/msg/PointCloud2",
                                      typestore=STORE)
        c_odom = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=STORE)
        c_tf = writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=STORE)
        for i, cloud in enumerate(clouds):
            ns = 10**9 + i * 10**8
            src = cloud.reshape(-1)[cloud["range"].reshape(-1) > 0]
            points = np.zeros(len(src), POINT)
            for name in "xyz":
                points[name] = src[name]
            points["intensity"] = src["reflectivity"]
            points["ring"] = src["ring"]
            points["time"] = src["t"] * 1e-9
            points = points[rng.permutation(len(points))]
            tf = T["tf2_msgs/msg/TFMessage"](transforms=[
                _transform(ns, "world", "base", 2.0 * i), _transform(ns, "base", "lidar", 0.1)])
            for conn, msg in ((c_pts, _cloud_msg(points, ns)), (c_odom, _odometry(ns, 0.5 * i)),
                              (c_tf, tf)):
                writer.write(conn, ns, STORE.serialize_ros1(msg, msg.__msgtype__))
    return path


def test_unorganized_cloud_projects_with_exact_point_index(velodyne_like_bag):
    with open_bag(velodyne_like_bag) as rec:
        assert rec.layout == "unorganized" and rec.topic == "/velodyne_points"
        assert len(rec) == 3
        assert rec.geometry.H == 128 and rec.geometry.W == 1024
        for frame in rec:
            frame.validate()
            assert frame.channels_present() == ["range", "signal"]
            valid = frame.point_index >= 0
            assert valid.mean() > 0.5
            idx = frame.point_index[valid]
            pts = frame.points
            src_xyz = np.stack([pts[n][idx] for n in "xyz"], -1)
            np.testing.assert_array_equal(frame.xyz[valid], src_xyz)
            np.testing.assert_array_equal(frame.signal[valid], pts["intensity"][idx])
            np.testing.assert_allclose(frame.range[valid], np.linalg.norm(src_xyz, axis=-1),
                                       rtol=1e-5)
            # Column times: those of the column's points (beams of a column differ by their
            # azimuth offsets, up to 12 columns = 1.2 ms on this OS1), modulo the 0.1 s
            # revolution in the column where the scan starts and ends.
            t_points = pts["time"][idx] - pts["time"].min()
            cols = np.nonzero(valid)[1]
            gap = (frame.timestamps[cols] - t_points + 0.05) % 0.1 - 0.05
            assert np.abs(gap).max() < 2e-3
            assert frame.timestamps.min() >= 0 and frame.timestamps.max() <= t_points.max()


def test_organized_layout_on_an_unorganized_cloud_is_refused(velodyne_like_bag):
    with pytest.raises(LidarEnhError) as excinfo:
        open_bag(velodyne_like_bag, layout="tiers")
    message = str(excinfo.value)
    assert str(velodyne_like_bag) in message and "organized cloud" in message


def test_odometry_is_the_default_ground_truth(velodyne_like_bag):
    with open_bag(velodyne_like_bag) as rec:
        truth = rec.ground_truth
        assert truth.frame == "/odom" and len(truth) == 3
        np.testing.assert_allclose(truth.positions[:, 0], [0.0, 0.5, 1.0])


def test_tf_ground_truth_by_child_frame(velodyne_like_bag):
    with open_bag(velodyne_like_bag, gt_topic="/tf:base") as rec:
        truth = rec.ground_truth
        assert "world->base" in truth.frame
        np.testing.assert_allclose(truth.positions[:, 0], [0.0, 2.0, 4.0])
    with open_bag(velodyne_like_bag, gt_topic="") as rec:
        assert rec.ground_truth is None


@pytest.fixture(scope="module")
def tiers_variant_bag(tmp_path_factory):
    """The city clouds as an older driver wrote them: topic /os_cloud_nodee/points, `noise`
    instead of `ambient`, no `range` field (its bytes left as padding), no image topics."""
    path = tmp_path_factory.mktemp("bags") / "tiers_variant.bag"
    with AnyReader([shared_path("bags/os1-128-city-3scans.bag")]) as reader:
        conns = [c for c in reader.connections if c.topic == "/os_cloud_node/points"]
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
    with Writer(path) as writer:
        conn = writer.add_connection("/os_cloud_nodee/points", "sensor_msgs/msg/PointCloud2",
                                     typestore=STORE)
        for i, msg in enumerate(msgs):
            fields = [T["sensor_msgs/msg/PointField"](
                name="noise" if f.name == "ambient" else f.name, offset=f.offset,
                datatype=f.datatype, count=f.count) for f in msg.fields if f.name != "range"]
            out = T["sensor_msgs/msg/PointCloud2"](
                header=_header(10**9 + i * 10**8, "os_sensor"), height=msg.height,
                width=msg.width, fields=fields, is_bigendian=False, point_step=msg.point_step,
                row_step=msg.row_step, data=msg.data, is_dense=False)
            writer.write(conn, 10**9 + i * 10**8, STORE.serialize_ros1(out, out.__msgtype__))
    return path, [cloud_to_array(m) for m in msgs]


def test_tiers_variant_without_range_field_or_images(tiers_variant_bag):
    path, originals = tiers_variant_bag
    with open_bag(path) as rec:
        assert rec.layout == "tiers" and rec.topic == "/os_cloud_nodee/points"
        assert rec.geometry.pixel_shift_by_row.tolist() == [24, 16, 8, 0] * 32
        assert "point azimuths" in rec.describe()["stagger"]
        assert rec.ground_truth is None
        for frame, original in zip(rec, originals, strict=True):
            assert frame.channels_present() == ["range", "near_ir", "reflectivity"]
            valid = frame.valid
            idx = frame.point_index[valid]
            truth = original.reshape(-1)
            # range derived from xyz and the estimated geometry = the driver's range field
            np.testing.assert_allclose(frame.range[valid], truth["range"][idx] * 1e-3, atol=1e-3)
            np.testing.assert_array_equal(frame.near_ir[valid], truth["ambient"][idx])
            assert (truth["range"].reshape(-1)[frame.point_index[valid]] > 0).all()
            assert (frame.point_index[~valid] == -1).all()
            assert valid.sum() == (truth["range"] > 0).sum()


def test_bz2_compressed_bag_reads_like_the_original(tmp_path):
    """The city bag's first scan and pose rewritten with BZ2 chunks (the original is LZ4)."""
    source = shared_path("bags/os1-128-city-3scans.bag")
    path = tmp_path / "bz2.bag"
    writer = Writer(path)
    writer.set_compression(Writer.CompressionFormat.BZ2)
    with AnyReader([source]) as reader, writer:
        out = {}
        for conn, t, raw in reader.messages():
            if conn.topic in ("/os_cloud_node/points", "/vrpn_client_node/optitest/pose"):
                if conn.topic not in out:
                    out[conn.topic] = writer.add_connection(conn.topic, conn.msgtype,
                                                            typestore=reader.typestore)
                    writer.write(out[conn.topic], t, raw)
    with open_bag(source) as original, open_bag(path) as rewritten:
        a, b = original[0], rewritten[0]
        assert rewritten.layout == "tiers" and len(rewritten) == 1
        np.testing.assert_array_equal(a.range, b.range)
        np.testing.assert_array_equal(a.point_index, b.point_index)
        np.testing.assert_array_equal(a.geometry.pixel_shift_by_row,
                                      b.geometry.pixel_shift_by_row)
        assert len(rewritten.ground_truth) == 1


def test_ouster_ros_clouds_without_metadata_topic(tmp_path):
    """The lab scans (destaggered, NaN = no return) recorded without /ouster/metadata: the
    shift comes from the per-point times and the geometry from the points."""
    source = shared_path("bags/os0-128-lab-2scans")
    path = tmp_path / "lab_points_only.bag"
    with AnyReader([source]) as reader:
        conns = [c for c in reader.connections if c.topic == "/ouster/points"]
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
    with Writer(path) as writer:
        conn = writer.add_connection("/ouster/points", "sensor_msgs/msg/PointCloud2",
                                     typestore=STORE)
        for msg in msgs:
            ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            fields = [T["sensor_msgs/msg/PointField"](name=f.name, offset=f.offset,
                                                      datatype=f.datatype, count=f.count)
                      for f in msg.fields]
            out = T["sensor_msgs/msg/PointCloud2"](
                header=_header(ns, "os_sensor"), height=msg.height, width=msg.width,
                fields=fields, is_bigendian=False, point_step=msg.point_step,
                row_step=msg.row_step, data=msg.data, is_dense=False)
            writer.write(conn, ns, STORE.serialize_ros1(out, out.__msgtype__))
    with open_bag(source) as with_meta, open_bag(path) as rec:
        assert rec.layout == "ouster-ros"
        assert rec.geometry.model == "OS-0-128" and "point times" in rec.geometry.source
        np.testing.assert_array_equal(rec.geometry.pixel_shift_by_row,
                                      with_meta.geometry.pixel_shift_by_row)
        # The top 16 beams see nothing indoors: theirs are extrapolated, the others fitted
        # (to ~0.1 deg: the nominal 36.2 mm lidar-to-sensor height is 38.2 mm on this unit,
        # which at a few metres tilts the fitted altitudes by a few hundredths of a degree).
        seen = with_meta[0].valid.any(axis=1)
        assert seen[16:].all() and not seen[:16].any()
        alt, true_alt = rec.geometry.beam_altitude_deg, with_meta.geometry.beam_altitude_deg
        np.testing.assert_allclose(alt[seen], true_alt[seen], atol=0.1)
        np.testing.assert_allclose(alt[~seen], true_alt[~seen], atol=0.5)
        assert any("interpolated" in note for note in rec.notes)
        assert abs(rec.geometry.lidar_to_sensor[2, 3] - 0.038195) < 5e-4  # fitted height
        for a, b in zip(with_meta, rec, strict=True):
            np.testing.assert_array_equal(a.point_index, b.point_index)
            np.testing.assert_array_equal(a.timestamps, b.timestamps)
            # Estimated geometry vs the driver's xyz: within 1 cm up to 20 m, and within
            # 0.03 deg beyond (the nominal beam-origin radius is 0.55 mm off on this unit).
            err = np.linalg.norm(rec.geometry.xyz(b.range) - b.xyz, axis=-1)[b.valid]
            rng = b.range[b.valid]
            assert err[rng < 20].max() < 0.01
            assert (err / rng).max() < np.deg2rad(0.03)
