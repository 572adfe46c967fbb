"""Write lidar scans as ROS bags in the two layouts real datasets use (rosbags 0.9 - 0.11).

* ``"tiers"``: ROS1 bag, LZ4 chunks, ouster_example 2.x driver layout as in the TIERS datasets:
  ``/os_cloud_node/points`` organized H x W, STAGGERED (cloud column = measurement column),
  no return = xyz 0; fields x y z intensity (f32) t (u32 ns from scan start) reflectivity
  (u16) ring (u8) ambient (u16) range (u32 mm), point_step 48; images
  ``/img_node/{range,signal,reflec,nearir}_image`` (mono16, destaggered).
* ``"ouster-ros"``: ROS2 bag (sqlite3), ouster-ros >= 0.10 layout: ``/ouster/points``
  organized, DESTAGGERED, no return = NaN; the same fields with ring u16; images
  ``/ouster/{range,signal,reflec,nearir}_image``; ``/ouster/metadata`` (std_msgs/String, the
  sensor metadata JSON), written once before the first scan.

Both carry ground truth as ``geometry_msgs/PoseStamped`` on ``/vrpn_client_node/<name>/pose``
(frame ``world``), one per scan at the scan stamp. Image topics are linear (range in 4 mm
units, signal and near-IR in counts, reflectivity x 257): readers build channels from the cloud
fields, as DESIGN.md says.

Nothing here depends on the wall clock, so the same scans give the same bytes.
"""

from __future__ import annotations

import inspect
import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from lidarenh.errors import ConfigError
from lidarenh.sensor.geometry import SensorGeometry

LAYOUTS = ("tiers", "ouster-ros")
GT_NAME = "lidarenh_sim"
FRAME_ID = "os_sensor"
POINT_STEP = 48
_FLOAT32, _UINT8, _UINT16, _UINT32 = 7, 2, 4, 6


def point_dtype(layout: str) -> np.dtype:
    """Structured dtype of one cloud point in `layout` (offsets as the drivers write them)."""
    ring = np.uint8 if layout == "tiers" else np.uint16
    return np.dtype(
        {
            "names": ["x", "y", "z", "intensity", "t", "reflectivity", "ring", "ambient", "range"],
            "formats": ["<f4", "<f4", "<f4", "<f4", "<u4", "<u2", ring, "<u2", "<u4"],
            "offsets": [0, 4, 8, 16, 20, 24, 26, 28, 32],
            "itemsize": POINT_STEP,
        }
    )


def ouster_metadata(geometry: SensorGeometry) -> dict:
    """Ouster sensor metadata (current nested format, millimetres) describing `geometry`."""
    b2l = geometry.beam_to_lidar.copy()
    b2l[:3, 3] *= 1000.0
    l2s = geometry.lidar_to_sensor.copy()
    l2s[:3, 3] *= 1000.0
    mode = f"{geometry.W}x{int(round(geometry.frequency_hz))}"
    profile = "RNG19_RFL8_SIG16_NIR16"
    return {
        "beam_intrinsics": {
            "beam_altitude_angles": geometry.beam_altitude_deg.tolist(),
            "beam_azimuth_angles": geometry.beam_azimuth_deg.tolist(),
            "beam_to_lidar_transform": b2l.reshape(-1).tolist(),
            "lidar_origin_to_beam_origin_mm": float(b2l[0, 3]),
        },
        "config_params": {
            "lidar_mode": mode,
            "udp_profile_lidar": profile,
            "azimuth_window": [0, 360000],
            "columns_per_packet": 16,
        },
        "lidar_data_format": {
            "columns_per_frame": geometry.W,
            "columns_per_packet": 16,
            "pixels_per_column": geometry.H,
            "pixel_shift_by_row": geometry.pixel_shift_by_row.tolist(),
            "column_window": list(geometry.column_window),
            "udp_profile_lidar": profile,
            "fps": int(round(geometry.frequency_hz)),
        },
        "lidar_intrinsics": {"lidar_to_sensor_transform": l2s.reshape(-1).tolist()},
        "sensor_info": {
            "prod_line": geometry.model,
            "prod_sn": "simulated",
            "build_rev": "lidarenh-sim",
            "status": "RUNNING",
        },
    }


def _open_ros2_writer(path: Path):
    from rosbags.rosbag2 import Writer

    # rosbags >= 0.10 asks for an explicit bag format version; 0.9 writes version 8 anyway
    if "version" in inspect.signature(Writer.__init__).parameters:
        return Writer(path, version=8)
    return Writer(path)


class RosBagWriter:
    """Context manager around a rosbags writer: the typestore, connections and messages that
    every bag this package writes shares (ROS1 LZ4-chunked or ROS2 sqlite3 format 8).

    Subclasses fill ``self.topics`` (key -> (topic, msgtype)) before ``__enter__``, write with
    :meth:`_write` and count written scans in ``self.seq`` (the ROS1 header ``seq``).

    Args:
        path: the .bag file (ROS1) or the bag folder (ROS2); must not exist.
        ros1: write ROS1 (True) or ROS2 (False).
    """

    def __init__(self, path: Path | str, ros1: bool) -> None:
        from rosbags.typesys import Stores, get_typestore

        self.path, self.ros1 = Path(path), ros1
        self.store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        if ros1:
            from rosbags.rosbag1 import Writer

            self.writer = Writer(self.path)
            self.writer.set_compression(Writer.CompressionFormat.LZ4)
        else:
            self.writer = _open_ros2_writer(self.path)
        self.topics: dict[str, tuple[str, str]] = {}
        self.conn: dict[str, object] = {}
        self.seq = 0

    def __enter__(self):
        self.writer.open()
        for key, (topic, msgtype) in self.topics.items():
            self.conn[key] = self.writer.add_connection(topic, msgtype, typestore=self.store)
        return self

    def __exit__(self, *exc) -> None:
        self.writer.close()

    def _header(self, stamp_ns: int, frame_id: str):
        t = self.store.types
        stamp = t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        if self.ros1:
            return t["std_msgs/msg/Header"](seq=self.seq, stamp=stamp, frame_id=frame_id)
        return t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)

    def _write(self, key: str, stamp_ns: int, msg) -> None:
        serialize = self.store.serialize_ros1 if self.ros1 else self.store.serialize_cdr
        self.writer.write(self.conn[key], stamp_ns, serialize(msg, msg.__msgtype__))

    def _pose(self, stamp_ns: int, pose: np.ndarray):
        """``geometry_msgs/PoseStamped`` (frame ``world``) of a (4, 4) world <- sensor pose."""
        t = self.store.types
        q = Rotation.from_matrix(pose[:3, :3]).as_quat()  # x, y, z, w
        p = pose[:3, 3]
        return t["geometry_msgs/msg/PoseStamped"](
            header=self._header(stamp_ns, "world"),
            pose=t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=t["geometry_msgs/msg/Quaternion"](
                    x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
                ),
            ),
        )


class BagWriter(RosBagWriter):
    """Context manager writing one simulated scan at a time.

    Args:
        path: the .bag file (tiers) or the bag folder (ouster-ros); must not exist.
        layout: "tiers" or "ouster-ros".
        geometry: sensor geometry (stagger for tiers, metadata JSON for ouster-ros).
    """

    def __init__(self, path: Path | str, layout: str, geometry: SensorGeometry) -> None:
        if layout not in LAYOUTS:
            raise ConfigError(
                f"unknown bag layout {layout!r}: expected one of {', '.join(LAYOUTS)}"
            )
        super().__init__(path, ros1=layout == "tiers")
        self.layout, self.geometry = layout, geometry
        self.dtype = point_dtype(layout)
        ns = "/os_cloud_node" if self.ros1 else "/ouster"
        img = "/img_node" if self.ros1 else "/ouster"
        self.topics["points"] = (f"{ns}/points", "sensor_msgs/msg/PointCloud2")
        if not self.ros1:
            self.topics["metadata"] = ("/ouster/metadata", "std_msgs/msg/String")
        for name in ("range", "signal", "reflec", "nearir"):
            self.topics[name] = (f"{img}/{name}_image", "sensor_msgs/msg/Image")
        pose_topic = f"/vrpn_client_node/{GT_NAME}/pose"
        self.topics["pose"] = (pose_topic, "geometry_msgs/msg/PoseStamped")

    def write_scan(self, stamp_ns: int, scan: dict, pose: np.ndarray) -> None:
        """Write one scan and its ground-truth pose.

        Args:
            stamp_ns: scan start time (first measurement column), ns.
            scan: destaggered (H, W) arrays: ``range_mm`` u32, ``xyz`` (H, W, 3) f32 (sensor
                frame; ignored where range is 0), ``signal`` f32, ``reflectivity`` u16,
                ``near_ir`` u16, and ``t_ns`` u32 per pixel (its measurement column's time).
            pose: (4, 4) world <- sensor at `stamp_ns`.
        """
        t = self.store.types
        if self.seq == 0 and not self.ros1:
            text = json.dumps(ouster_metadata(self.geometry), sort_keys=True)
            self._write("metadata", stamp_ns, t["std_msgs/msg/String"](data=text))
        cloud = self._cloud(scan)
        h, w = cloud.shape
        fields = [
            t["sensor_msgs/msg/PointField"](
                name=n,
                offset=self.dtype.fields[n][1],
                datatype=_datatype(self.dtype.fields[n][0]),
                count=1,
            )
            for n in self.dtype.names
        ]
        msg = t["sensor_msgs/msg/PointCloud2"](
            header=self._header(stamp_ns, FRAME_ID),
            height=h,
            width=w,
            fields=fields,
            is_bigendian=False,
            point_step=POINT_STEP,
            row_step=POINT_STEP * w,
            data=np.frombuffer(cloud.tobytes(), dtype=np.uint8),
            is_dense=False,
        )
        self._write("points", stamp_ns, msg)
        images = {
            "range": np.minimum(np.round(scan["range_mm"] / 4.0), 65535),
            "signal": np.minimum(scan["signal"], 65535),
            "reflec": np.minimum(scan["reflectivity"].astype(np.float64) * 257.0, 65535),
            "nearir": scan["near_ir"],
        }
        for key, image in images.items():
            pix = np.ascontiguousarray(image, dtype="<u2")
            img = t["sensor_msgs/msg/Image"](
                header=self._header(stamp_ns, FRAME_ID),
                height=h,
                width=w,
                encoding="mono16",
                is_bigendian=0,
                step=2 * w,
                data=np.frombuffer(pix.tobytes(), dtype=np.uint8),
            )
            self._write(key, stamp_ns, img)
        self._write("pose", stamp_ns, self._pose(stamp_ns, pose))
        self.seq += 1

    def _cloud(self, scan: dict) -> np.ndarray:
        """(H, W) structured cloud in this layout's column order and no-return convention."""
        g = self.geometry
        valid = scan["range_mm"] > 0
        xyz = scan["xyz"].astype(np.float32)
        xyz = np.where(valid[..., None], xyz, np.float32(0.0 if self.ros1 else np.nan))
        cloud = np.zeros((g.H, g.W), dtype=self.dtype)
        cloud["x"], cloud["y"], cloud["z"] = xyz[..., 0], xyz[..., 1], xyz[..., 2]
        cloud["intensity"] = scan["signal"]
        cloud["t"] = scan["t_ns"]
        cloud["reflectivity"] = scan["reflectivity"]
        cloud["ring"] = np.arange(g.H)[:, None]
        cloud["ambient"] = scan["near_ir"]
        cloud["range"] = scan["range_mm"]
        if not self.ros1:
            return cloud
        # Stagger into calloc'ed memory (np.zeros; zeros_like fills field by field): structured
        # copies skip the padding bytes, and uninitialised padding would change the bag's bytes
        # from run to run.
        staggered = np.zeros(cloud.shape, dtype=cloud.dtype)
        staggered[np.arange(g.H)[:, None], g.measurement_columns()] = cloud
        return staggered


def _datatype(dtype: np.dtype) -> int:
    """sensor_msgs/PointField datatype code of a numpy scalar type."""
    return {
        np.dtype("<f4"): _FLOAT32,
        np.dtype("u1"): _UINT8,
        np.dtype("<u2"): _UINT16,
        np.dtype("<u4"): _UINT32,
    }[np.dtype(dtype)]
