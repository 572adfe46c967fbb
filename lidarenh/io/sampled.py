"""Sampled clouds out: the points a keypoint sampler kept, as a ROS bag or one .npz per scan.

What a scan's sampled cloud holds (:func:`sampled_points`):

* inputs that keep their source cloud (bags, cloud folders: ``frame.points``): the chosen
  points with ALL their original fields, byte layout and field offsets unchanged, in
  increasing point-index order;
* inputs without one (Ouster pcap / osf): ``x y z`` (f32, m, sensor frame) of the chosen
  pixels, ``t`` (u32, ns from scan start, the pixel's measurement column), ``ring`` (u16, image
  row), ``range`` (f32, m) and every channel the recording has (``signal``, ``near_ir``,
  ``reflectivity``, f32 sensor units).

Bag output (:class:`SampledBagWriter`; ROS1 when the path ends in ``.bag``, else a ROS2
folder, rosbags 0.9 - 0.11):

* the cloud topic of the input (``/ouster/points`` for inputs that are not bags), as an
  UNORGANIZED ``sensor_msgs/PointCloud2`` (height 1, width N), stamped with the scan stamp;
* the ground truth, when the recording has one, as ``geometry_msgs/PoseStamped`` (frame
  ``world``) on the input's pose topic name (``/lidarenh/ground_truth`` for side files and TF),
  every pose the recording has, at its own stamp;
* ``/lidarenh/keypoints``: per scan a ``sensor_msgs/PointCloud2`` (height 1) of the tracked
  keypoints with fields ``u`` ``v`` (f32, native pixel column / row, pixel centres at
  integers), ``kind`` (u8, index into the combination's image kinds), ``index`` (i4, row of
  the keypoint's point in the same scan's sampled cloud). A PointCloud2, not a
  Float32MultiArray, so the fields are named and typed and ROS tools can read them;
* ``/lidarenh/sampler``: one ``std_msgs/String`` with JSON (combination and its kinds, in
  ``kind`` order, detector, models with their card sha256, source recording).

.npz output: ``OUT/<scan:06d>.npz`` with ``points`` (the structured sampled cloud),
``indices`` (int64 source point indices), ``stamp_ns``, ``keypoints`` (the structured
keypoint table above), ``pose`` (4x4, NaN without ground truth), plus ``OUT/sampler.json``
and ``OUT/ground_truth.tum`` when there is ground truth.

Outputs appear atomically (:class:`lidarenh.io.atomic.AtomicOutput`): they are written
beside their final name and renamed onto it when complete; an older output stays until then.
:func:`read_sampled` reads either format back.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.bags import truth as rosbag_truth
from lidarenh.io.bags.anyreader import bag_reader, read_errors
from lidarenh.io.bags.pointcloud2 import cloud_to_array
from lidarenh.io.bags.write import RosBagWriter
from lidarenh.io.clouds.to_frame import TIME_FIELDS, find_field, times_s
from lidarenh.io.frame import LidarFrame
from lidarenh.io.trajectory import read_trajectory

KEYPOINT_TOPIC = "/lidarenh/keypoints"
SAMPLER_TOPIC = "/lidarenh/sampler"
GT_TOPIC = "/lidarenh/ground_truth"
DEFAULT_CLOUD_TOPIC = "/ouster/points"
FRAME_ID = "os_sensor"
ROS_NAME = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")
KEYPOINT_DTYPE = np.dtype([("u", "<f4"), ("v", "<f4"), ("kind", "u1"), ("index", "<i4")])
# sensor_msgs/PointField datatype codes
_POINTFIELD = {"i1": 1, "u1": 2, "i2": 3, "u2": 4, "i4": 5, "u4": 6, "f4": 7, "f8": 8}


def _pixels_of(frame: LidarFrame, indices: np.ndarray) -> np.ndarray:
    """Flat pixel (row * W + col) of each point index (the pixel that names it)."""
    return frame.pixel_of(indices)


def sampled_points(frame: LidarFrame, indices: np.ndarray) -> np.ndarray:
    """(N,) structured array of the sampled points (see the module docstring)."""
    indices = np.asarray(indices, np.int64)
    pts = frame.points
    if pts is not None and pts.dtype.names and {"x", "y", "z"} <= set(pts.dtype.names):
        return np.ascontiguousarray(pts.reshape(-1)[indices])
    pix = _pixels_of(frame, indices)
    channels = [c for c in ("signal", "near_ir", "reflectivity") if getattr(frame, c) is not None]
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("t", "<u4"), ("ring", "<u2"),
                      ("range", "<f4")] + [(c, "<f4") for c in channels])
    out = np.zeros(len(indices), dtype)
    xyz = frame.xyz.reshape(-1, 3)[pix]
    out["x"], out["y"], out["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    mcol = frame.geometry.measurement_columns().reshape(-1)[pix]
    out["t"] = np.rint(np.maximum(frame.timestamps[mcol], 0.0) * 1e9).astype(np.uint32)
    out["ring"] = pix // frame.shape[1]
    out["range"] = frame.range.reshape(-1)[pix]
    for c in channels:
        out[c] = getattr(frame, c).reshape(-1)[pix]
    return out


def keypoint_table(keypoints: dict[str, dict], kinds: list[str], indices: np.ndarray):
    """Structured (M,) ``u v kind index`` table of a Sampler's ``keypoints(frame)`` output.

    ``index`` is the row of the keypoint's point in the sampled cloud (whose points are
    `indices`, sorted); -1 if it is not there (cannot happen for tracked keypoints).
    """
    parts = []
    for kind, found in keypoints.items():
        table = np.zeros(len(found["xy"]), KEYPOINT_DTYPE)
        table["u"], table["v"] = found["xy"][:, 0], found["xy"][:, 1]
        table["kind"] = kinds.index(kind)
        table["index"] = -1
        if len(indices):
            pos = np.clip(np.searchsorted(indices, found["point"]), 0, len(indices) - 1)
            table["index"] = np.where(indices[pos] == found["point"], pos, -1)
        parts.append(table)
    return np.concatenate(parts) if parts else np.zeros(0, KEYPOINT_DTYPE)


def _little_endian(cloud: np.ndarray) -> np.ndarray:
    """The cloud with every field little-endian, offsets and itemsize kept."""
    fields = cloud.dtype.fields
    if all(f[0].byteorder in "<|=" for f in fields.values()):
        return cloud
    dtype = np.dtype({"names": list(cloud.dtype.names),
                      "formats": [fields[n][0].newbyteorder("<") for n in cloud.dtype.names],
                      "offsets": [fields[n][1] for n in cloud.dtype.names],
                      "itemsize": cloud.dtype.itemsize})
    return cloud.astype(dtype)


class SampledBagWriter(RosBagWriter):
    """Write sampled scans as a ROS1 (``.bag``) or ROS2 (folder) bag; see the module docstring.

    Args:
        path: where to write (must not exist; :class:`lidarenh.io.atomic.AtomicOutput`
            gives an atomic one).
        cloud_topic: topic of the sampled clouds.
        gt_topic: topic of the ground-truth poses (None: no ground truth).
        info: JSON-able description written once on ``/lidarenh/sampler``.
    """

    def __init__(self, path: Path, *, cloud_topic: str, gt_topic: str | None, info: dict):
        super().__init__(path, ros1=Path(path).suffix == ".bag")
        self.topics.update({"cloud": (cloud_topic, "sensor_msgs/msg/PointCloud2"),
                            "keypoints": (KEYPOINT_TOPIC, "sensor_msgs/msg/PointCloud2"),
                            "sampler": (SAMPLER_TOPIC, "std_msgs/msg/String")})
        if gt_topic:
            self.topics["pose"] = (gt_topic, "geometry_msgs/msg/PoseStamped")
        self.info = info

    def _cloud_msg(self, stamp_ns: int, cloud: np.ndarray):
        t = self.store.types
        cloud = _little_endian(np.ascontiguousarray(cloud).reshape(-1))
        fields = []
        for name in cloud.dtype.names:
            ftype, offset = cloud.dtype.fields[name][:2]
            base, count = ftype.base, int(np.prod(ftype.shape)) if ftype.shape else 1
            code = _POINTFIELD.get(f"{base.kind}{base.itemsize}")
            if code is None:
                raise ConfigError(f"cloud field {name!r} of type {base} has no PointField type")
            fields.append(t["sensor_msgs/msg/PointField"](name=name, offset=offset,
                                                          datatype=code, count=count))
        step = cloud.dtype.itemsize
        return t["sensor_msgs/msg/PointCloud2"](
            header=self._header(stamp_ns, FRAME_ID), height=1, width=len(cloud), fields=fields,
            is_bigendian=False, point_step=step, row_step=step * len(cloud),
            data=np.frombuffer(cloud.tobytes(), dtype=np.uint8), is_dense=True,
        )

    def write_scan(self, stamp_ns: int, cloud: np.ndarray, keypoints: np.ndarray) -> None:
        """One scan: its sampled cloud (N,) and keypoint table (M,) (see the module docs)."""
        if self.seq == 0:
            text = json.dumps(self.info, sort_keys=True)
            self._write("sampler", stamp_ns, self.store.types["std_msgs/msg/String"](data=text))
        self._write("cloud", stamp_ns, self._cloud_msg(stamp_ns, cloud))
        self._write("keypoints", stamp_ns, self._cloud_msg(stamp_ns, keypoints))
        self.seq += 1

    def write_truth(self, stamps_ns: np.ndarray, poses: np.ndarray) -> None:
        """Ground-truth poses (N, 4, 4) world <- sensor at their stamps (ns)."""
        for stamp, pose in zip(np.asarray(stamps_ns, np.int64).tolist(), poses, strict=True):
            self._write("pose", stamp, self._pose(stamp, pose))


def truth_topic(recording) -> str | None:
    """Topic for the recording's ground truth: the input bag's pose topic name when it came
    from one, else GT_TOPIC (side files, TF); None when the recording has no ground truth."""
    truth = recording.ground_truth
    if truth is None:
        return None
    name = str(truth.frame).split(" (")[0]
    from_bag = getattr(recording, "topic", None) is not None
    if from_bag and ROS_NAME.fullmatch(name) and not name.startswith("/tf"):
        return name
    return GT_TOPIC


def write_npz_scan(folder: Path, number: int, frame: LidarFrame, indices: np.ndarray,
                   cloud: np.ndarray, keypoints: np.ndarray, pose: np.ndarray | None) -> Path:
    """``folder/<number:06d>.npz`` for one scan (see the module docstring)."""
    path = folder / f"{number:06d}.npz"
    np.savez(path, points=cloud, indices=np.asarray(indices, np.int64),
             stamp_ns=np.int64(frame.stamp_ns), keypoints=keypoints,
             pose=np.full((4, 4), np.nan) if pose is None else np.asarray(pose, np.float64))
    return path


def read_sampled(path: str | Path) -> tuple[list, object, dict]:
    """Read back what :func:`lidarenh.sampling.runner.write_samples` wrote (a bag or a .npz folder).

    Returns:
        (scans, ground_truth, info): per scan (stamp_ns, xyz (N, 3) float64 m, per-point time
        (N,) float64 seconds from scan start or None), every point of the written cloud; the
        Trajectory written with them, or None; the sampler description written with them.
    """
    path = Path(path)
    if path.is_dir() and (path / "sampler.json").exists():
        clouds = []
        for file in sorted(path.glob("[0-9]*.npz")):
            with np.load(file) as z:
                clouds.append((int(z["stamp_ns"]), z["points"]))
        import json

        tum = path / "ground_truth.tum"
        truth = read_trajectory(tum) if tum.exists() else None
        info = json.loads((path / "sampler.json").read_text())
    else:
        clouds, truth, info = _read_sampled_bag(path)
    scans = []
    for stamp, cloud in clouds:
        xyz = np.stack([cloud["x"], cloud["y"], cloud["z"]], axis=1).astype(np.float64)
        name = find_field(cloud.dtype.names or (), TIME_FIELDS)
        scans.append((stamp, xyz, None if name is None else times_s(cloud[name])))
    return scans, truth, info


def _read_sampled_bag(path: Path):
    """(stamp_ns, structured cloud) of the sampled-cloud topic, the ground truth, the info."""
    import json
    from contextlib import closing

    with closing(bag_reader(path)) as bag, read_errors(path, "the sampled clouds"):
        conns = {c.topic: c for c in bag.connections}
        if SAMPLER_TOPIC not in conns:
            raise LidarEnhError(f"{path}: expected a bag written by lidarenh sample "
                                f"(with {SAMPLER_TOPIC}), found none")
        clouds = [c for c in bag.connections if c.msgtype == "sensor_msgs/msg/PointCloud2"
                  and c.topic != KEYPOINT_TOPIC]
        poses = [c for c in bag.connections if c.msgtype in rosbag_truth.POSE_TYPES]
        _, _, raw = next(iter(bag.messages(connections=[conns[SAMPLER_TOPIC]])))
        info = json.loads(bag.deserialize(raw, conns[SAMPLER_TOPIC].msgtype).data)
        out, entries = [], []
        for conn, bag_time, raw in bag.messages(connections=clouds + poses):
            msg = bag.deserialize(raw, conn.msgtype)
            if conn.msgtype in rosbag_truth.POSE_TYPES:
                entries.extend(rosbag_truth.poses_of(msg, conn.msgtype, bag_time, None))
            else:
                out.append((rosbag_truth.stamp_ns(msg.header, bag_time),
                            cloud_to_array(msg).reshape(-1)))
    truth = rosbag_truth.trajectory_from_entries(entries, poses[0].topic) if entries else None
    return out, truth, info
