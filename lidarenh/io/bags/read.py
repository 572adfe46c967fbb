"""ROS1 and ROS2 bags of lidar scans, read through rosbags (0.9.20 to 0.11).

Three layouts are understood (see DESIGN.md, "Bag layouts"), chosen from the data unless
`layout` says:

* ``"ouster-ros"`` (ouster-ros >= 0.10): organized, DESTAGGERED cloud, NaN = no return, the
  sensor JSON on ``/ouster/metadata``;
* ``"tiers"`` (ouster_example 2.x, the TIERS datasets): organized, STAGGERED cloud, xyz 0 = no
  return, usually no metadata: the geometry is estimated from the points
  (:mod:`lidarenh.sensor.estimate`), the shift exactly from the range image when one was
  recorded;
* ``"unorganized"``: a 1 x N cloud of any spinning lidar, projected spherically.

Channels come from the cloud's fields, never from the image topics. Ground truth comes from a
pose, odometry or TF topic (:mod:`lidarenh.io.bags.truth`).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import closing
from pathlib import Path

import numpy as np

from lidarenh.errors import fail
from lidarenh.io.bags import truth as rosbag_truth
from lidarenh.io.bags.anyreader import bag_reader, message_stamps, read_errors, reader_is_open
from lidarenh.io.bags.pointcloud2 import cloud_to_array
from lidarenh.io.clouds.layout import choose_layout
from lidarenh.io.clouds.to_frame import channel_fields, organized_frame, unorganized_frame
from lidarenh.io.frame import CHANNELS, LidarFrame
from lidarenh.io.trajectory import Trajectory
from lidarenh.sensor.geometry import SensorGeometry

CLOUD_TYPE = "sensor_msgs/msg/PointCloud2"
IMAGE_TYPE = "sensor_msgs/msg/Image"
STRING_TYPE = "std_msgs/msg/String"
# Preferred cloud topics, best first; any other PointCloud2 topic comes after these.
CLOUD_TOPICS = ("/ouster/points", "/os_cloud_node/points", "/os_cloud_nodee/points",
                "/os0_cloud_node/points", "/os1_cloud_node/points", "/os2_cloud_node/points")


def open_bag(
    path: str | Path,
    *,
    topic: str | None = None,
    layout: str | None = None,
    gt_topic: str | None = None,
    metadata: object = None,
    columns: int | None = None,
) -> BagRecording:
    """Open a ROS1 ``.bag`` (plain, LZ4 or BZ2 chunks) or a ROS2 bag folder of lidar scans.

    Args:
        path: the .bag file, or the ROS2 folder (its metadata.yaml or .db3/.mcap also work).
        topic: the PointCloud2 topic; default the Ouster topics, else the busiest cloud topic.
        layout: "ouster-ros", "tiers" or "unorganized"; default found from the data.
        gt_topic: ground-truth topic (PoseStamped, PoseWithCovarianceStamped, Odometry,
            TransformStamped or TFMessage; ``"/tf:child_frame"`` picks one TF child); default
            found by type and name; ``""`` for none.
        metadata: Ouster sensor JSON (path, text, dict) or a SensorGeometry, overriding the
            metadata topic; default the bag's ``*/metadata`` String topic if any.
        columns: image width for unorganized clouds (default 1024).

    Raises:
        LidarEnhError: one sentence naming the bag, for anything it cannot read.
    """
    path = Path(path)
    reader = bag_reader(path)
    try:
        return BagRecording(path, reader, topic=topic, layout=layout, gt_topic=gt_topic,
                            metadata=metadata, columns=columns)
    except BaseException:
        reader.close()
        raise


class BagRecording:
    """The scans of one PointCloud2 topic of a bag, as LidarFrames (implements Recording).

    Attributes:
        path: the bag.
        topic: the cloud topic read.
        layout: "ouster-ros", "tiers" or "unorganized".
        geometry: from metadata (topic or argument), estimated from the first scan, or (for
            unorganized clouds) fitted by the projection on the first scan.
        ground_truth: Trajectory from the ground-truth topic, or None (read on first use).
    """

    def __init__(self, path: Path, reader, *, topic, layout, gt_topic, metadata, columns):
        self.path = path
        self._reader = reader
        self._columns = columns or 1024
        self._connections = list(reader.connections)
        self.format = "ROS2 bag" if reader.is2 else "ROS1 bag"
        self.notes: list[str] = []
        self.topic = self._pick_topic(topic)
        self._clouds = [c for c in self._connections if c.topic == self.topic]
        self._count = sum(c.msgcount for c in self._clouds)
        if self._count == 0:
            raise fail(path, f"messages on {self.topic}", "none")
        self._stamps: np.ndarray | None = None
        self._gt_topic = gt_topic
        self._truth: Trajectory | None | bool = False  # False = not read yet
        first_bag_time, first = self._first_cloud()
        self.fields = first.dtype.names or ()
        self._first_stamp = first_bag_time
        self._channel_fields = channel_fields(self.fields)
        geometry, source = self._metadata_geometry(metadata)
        choice = choose_layout(first, where=path, layout=layout, geometry=geometry,
                               geometry_source=source, columns=self._columns,
                               range_image=self._range_image)
        self.layout, self.geometry = choice.name, choice.geometry
        self.geometry_source, self._stagger_method = choice.geometry_source, choice.stagger_method
        self.notes.extend(choice.notes)

    # --- Recording protocol ------------------------------------------------------------------
    def __len__(self) -> int:
        return self._count

    def __getitem__(self, index: int) -> LidarFrame:
        if not -len(self) <= index < len(self):
            raise IndexError(f"{self.path}: scan {index} out of range (it has {len(self)})")
        index %= len(self)
        stamps = self._message_stamps()
        t = int(stamps[index])
        nth = index - int(np.searchsorted(stamps, t))  # several clouds may share a bag time
        with read_errors(self.path, f"scan {index} of {self.topic}"):
            found = list(self._reader.messages(connections=self._clouds, start=t, stop=t + 1))
            conn, bag_time, raw = found[nth]
            msg = self._reader.deserialize(raw, conn.msgtype)
        return self._frame(msg, bag_time, index)

    def __iter__(self) -> Iterator[LidarFrame]:
        index = 0
        messages = self._reader.messages(connections=self._clouds)
        while True:
            with read_errors(self.path, f"scan {index} of {self.topic}"):
                item = next(messages, None)
                if item is None:
                    return
                conn, bag_time, raw = item
                msg = self._reader.deserialize(raw, conn.msgtype)
            yield self._frame(msg, bag_time, index)
            index += 1

    @property
    def ground_truth(self) -> Trajectory | None:
        """Poses from the ground-truth topic (read once, on first use), or None."""
        if self._truth is False:
            self._truth = self._read_truth()
        return self._truth

    def describe(self) -> dict:
        """Facts for ``lidarenh info``."""
        present = [c for c in CHANNELS if c == "range" or self._channel_fields[c] is not None]
        truth = self.ground_truth
        geo = self.geometry
        return {
            "format": self.format,
            "path": str(self.path),
            "layout": self.layout,
            "topic": self.topic,
            "sensor": geo.model,
            "shape": [geo.H, geo.W],
            "frequency_hz": geo.frequency_hz,
            "scans": len(self),
            "fields": list(self.fields),
            "channels_present": present,
            "channels_absent": [c for c in CHANNELS if c not in present],
            "channel_fields": {c: f for c, f in self._channel_fields.items() if f},
            "geometry": self.geometry_source or geo.source,
            "stagger": f"{_shift_summary(geo.pixel_shift_by_row)} ({self._stagger_method})",
            "ground_truth": None if truth is None else f"{truth.frame} ({len(truth)} poses)",
            "topics": {c.topic: f"{c.msgtype} ({c.msgcount})" for c in self._connections},
            "notes": list(self.notes),
        }

    # --- resources ---------------------------------------------------------------------------
    def close(self) -> None:
        """Close the bag file."""
        reader = getattr(self, "_reader", None)  # None too when __init__ failed before it
        if reader is not None and reader_is_open(reader):
            reader.close()

    def __del__(self) -> None:
        # a recording dropped without close() (most callers just read it) closes its file
        # rather than leaving it to the garbage collector's ResourceWarning
        self.close()

    def __enter__(self) -> BagRecording:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __getstate__(self) -> dict:
        """Pickle without the open file (DataLoader workers reopen it)."""
        state = dict(self.__dict__)
        for name in ("_reader", "_connections", "_clouds"):  # they hold the file handle
            state[name] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._reader = bag_reader(self.path)
        self._connections = list(self._reader.connections)
        self._clouds = [c for c in self._connections if c.topic == self.topic]

    # --- frames ------------------------------------------------------------------------------
    def _frame(self, msg, bag_time: int, index: int) -> LidarFrame:
        cloud = cloud_to_array(msg)
        stamp = rosbag_truth.stamp_ns(msg.header, bag_time)
        where = f"{self.path} scan {index}"
        if self.layout == "unorganized":
            return unorganized_frame(cloud.reshape(-1), geometry=self.geometry, stamp_ns=stamp,
                                     source=str(self.path), index=index)
        if cloud.shape != (self.geometry.H, self.geometry.W):
            raise fail(where, f"an organized {self.geometry.H} x {self.geometry.W} cloud "
                       f"like the first scan", f"{cloud.shape[0]} x {cloud.shape[1]}")
        return organized_frame(cloud, self.geometry, staggered=self.layout == "tiers",
                               stamp_ns=stamp, source=str(self.path), index=index)

    # --- opening -----------------------------------------------------------------------------
    def _pick_topic(self, topic: str | None) -> str:
        clouds = [c for c in self._connections if c.msgtype == CLOUD_TYPE]
        listing = ", ".join(sorted({f"{c.topic} ({c.msgtype})" for c in self._connections}))
        if topic is not None:
            match = [c for c in self._connections if c.topic == topic]
            if not match:
                raise fail(self.path, f"topic {topic}", f"only {listing or 'no topics'}")
            if match[0].msgtype != CLOUD_TYPE:
                raise fail(self.path, f"{topic} to be a sensor_msgs/PointCloud2 topic",
                           f"{match[0].msgtype}")
            return topic
        if not clouds:
            raise fail(self.path, "a sensor_msgs/PointCloud2 topic",
                       f"only {listing}" if listing else "no topics at all")
        counts: dict[str, int] = {}
        for c in clouds:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        preferred = [t for t in CLOUD_TOPICS if t in counts]
        chosen = preferred[0] if preferred else max(sorted(counts), key=counts.get)
        if len(counts) > 1:
            self.notes.append(f"cloud topics {', '.join(sorted(counts))}: reading {chosen}")
        return chosen

    def _first_cloud(self) -> tuple[int, np.ndarray]:
        with read_errors(self.path, f"the first message of {self.topic}"):
            conn, bag_time, raw = next(iter(self._reader.messages(connections=self._clouds)))
            msg = self._reader.deserialize(raw, conn.msgtype)
        return bag_time, cloud_to_array(msg)

    def _metadata_geometry(self, metadata) -> tuple[SensorGeometry | None, str]:
        """Geometry from the `metadata` argument or the bag's metadata topic, and its source."""
        if isinstance(metadata, SensorGeometry):
            return metadata, metadata.source or "given geometry"
        if metadata is not None:
            geometry = SensorGeometry.from_metadata(metadata)
            return geometry, f"metadata {geometry.source}"
        meta = [c for c in self._connections
                if c.msgtype == STRING_TYPE and c.topic.endswith("metadata")]
        if not meta:
            return None, ""
        with read_errors(self.path, f"the metadata message on {meta[0].topic}"):
            conn, _, raw = next(iter(self._reader.messages(connections=meta[:1])))
            text = self._reader.deserialize(raw, conn.msgtype).data
        geometry = SensorGeometry.from_metadata(text)
        geometry.source = f"{self.path} topic {conn.topic}"
        return geometry, geometry.source

    def _range_image(self, shape) -> tuple[np.ndarray | None, str]:
        """The driver's range image of the first scan, (H, W) float, when the bag has one."""
        topics = [c for c in self._connections if c.msgtype == IMAGE_TYPE and "range" in c.topic]
        for conn in topics:
            with read_errors(self.path, f"the first image of {conn.topic}"):
                for c, bag_time, raw in self._reader.messages(connections=[conn]):
                    msg = self._reader.deserialize(raw, c.msgtype)
                    image = decode_mono(msg)
                    if image is not None and image.shape == shape:
                        if abs(bag_time - self._first_stamp) < 50_000_000:
                            return image, conn.topic
                    break
        return None, ""

    def _message_stamps(self) -> np.ndarray:
        """(N,) sorted bag times of the cloud messages (read once, from the index if possible)."""
        if self._stamps is None:
            with read_errors(self.path, f"the message times of {self.topic}"):
                self._stamps = message_stamps(self._reader, self.path, self._clouds)
        return self._stamps

    def _read_truth(self) -> Trajectory | None:
        if self._gt_topic == "":
            return None
        topic, child = self._gt_topic, None
        if topic and ":" in topic:
            topic, child = topic.split(":", 1)
        if topic is None:
            candidates = rosbag_truth.truth_candidates(self._connections)
            if not candidates:
                return None
            topic = candidates[0]
        conns = [c for c in self._connections if c.topic == topic]
        if not conns:
            listing = ", ".join(rosbag_truth.truth_candidates(self._connections)) or "none"
            raise fail(self.path, f"ground-truth topic {topic}", f"pose topics {listing}")
        msgtype = conns[0].msgtype
        if msgtype not in (*rosbag_truth.POSE_TYPES, rosbag_truth.TF_TYPE):
            raise fail(self.path, f"{topic} to hold poses", msgtype)
        entries = []
        # A reader of its own, so reading poses never disturbs an iteration over the scans.
        with read_errors(self.path, f"the poses on {topic}"), closing(bag_reader(self.path)) as bag:
            for conn, bag_time, raw in bag.messages(
                connections=[c for c in bag.connections if c.topic == topic]
            ):
                msg = bag.deserialize(raw, conn.msgtype)
                entries.extend(rosbag_truth.poses_of(msg, conn.msgtype, bag_time, child))
        if not entries:
            return None
        return rosbag_truth.trajectory_from_entries(entries, topic)


def decode_mono(msg) -> np.ndarray | None:
    """(H, W) float64 of a mono16 / 16UC1 / mono8 / 32FC1 Image, or None for other encodings."""
    dtypes = {"mono16": "u2", "16UC1": "u2", "mono8": "u1", "8UC1": "u1", "32FC1": "f4"}
    code = dtypes.get(msg.encoding)
    if code is None:
        return None
    dtype = np.dtype((">" if msg.is_bigendian else "<") + code)
    data = np.asarray(msg.data, dtype=np.uint8).reshape(-1)
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if step < w * dtype.itemsize or data.size < h * step:
        return None
    rows = data[: h * step].reshape(h, step)[:, : w * dtype.itemsize]
    return np.ascontiguousarray(rows).view(dtype).astype(np.float64)


def _shift_summary(shift: np.ndarray) -> str:
    """Per-row shifts as text: the repeating pattern when there is one."""
    values = [int(s) for s in shift]
    for period in (1, 2, 4, 8, 16):
        if len(values) % period == 0 and values == values[:period] * (len(values) // period):
            return ",".join(map(str, values[:period])) + (" repeating" if period < len(values)
                                                          else "")
    return ",".join(map(str, values[:8])) + f",... by row ({min(values)}..{max(values)})"


warnings.filterwarnings("ignore", message="AnyReader should be instantiated", module="rosbags")
