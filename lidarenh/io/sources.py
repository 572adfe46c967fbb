"""`open_recording(path)`: open any supported recording, choosing the reader by content.

What is read, by the first bytes of a file (the suffix only decides what a mismatch is
called) or by what a folder holds:

=====================================  =====================================================
``#ROSBAG V2.0`` (any suffix)          ROS1 bag -> :func:`lidarenh.io.bags.read.open_bag`
folder with ``metadata.yaml``,         ROS2 bag -> :func:`lidarenh.io.bags.read.open_bag`
``*.db3`` or ``*.mcap``; SQLite or
MCAP file; the metadata.yaml itself
libpcap / pcapng magic; ``OSF``        :func:`lidarenh.io.ouster.pcap_osf.open_ouster`
KITTI odometry ``sequences/NN`` (or   :func:`lidarenh.io.clouds.kitti.open_kitti_odometry`
``dataset`` with ``sequence=``)
folder of .pcd/.bin/.ply, or one       :func:`lidarenh.io.clouds.folder.open_cloud_folder`
such file
=====================================  =====================================================

Where only a string fits (the command line), reader options may follow the path as a query:
``dataset?seq=00`` is ``open_recording("dataset", sequence="00")``. A folder of lidar images
(:mod:`lidarenh.io.images`) is refused with one sentence: it has no points, so it trains and
scores SR and colorization (``data.sources``, eval/sr_quality.py) but is never a recording.

Readers are imported only when used, so reading a folder of clouds never imports rosbags or
ouster-sdk. ``ground_truth=`` (a TUM, KITTI, TIERS csv file or pose folder) replaces the
recording's own poses.
"""

from __future__ import annotations

from pathlib import Path

from lidarenh.errors import ConfigError, LidarEnhError, fail
from lidarenh.io.bags.read import open_bag
from lidarenh.io.clouds.files import CLOUD_SUFFIXES
from lidarenh.io.clouds.folder import find_cloud_files, open_cloud_folder
from lidarenh.io.clouds.kitti import is_kitti_sequence, open_kitti_odometry
from lidarenh.io.gain import WithGain, parse_gain
from lidarenh.io.images import IMAGE_OPTIONS, is_image_folder, not_a_recording
from lidarenh.io.ouster.pcap_osf import open_ouster
from lidarenh.io.paths import split_query
from lidarenh.io.trajectory import Trajectory, detect_format, read_trajectory
from lidarenh.io.wrapped import WrappedRecording

EXPECTED = "a recording (ROS1 .bag, ROS2 bag folder, Ouster .pcap/.osf, or point cloud files)"
PCAP_MAGIC = (b"\xd4\xc3\xb2\xa1", b"\xa1\xb2\xc3\xd4", b"\x4d\x3c\xb2\xa1", b"\xa1\xb2\x3c\x4d",
              b"\x0a\x0d\x0d\x0a")
# Options of the unorganized-cloud readers: the ring count the user names (beams, or the
# sensor: a model name or {beams: N}), and the scans the ring model is fitted on / the
# recording holds, or a ring model fitted elsewhere (open_cloud_folder)
RING_OPTIONS = ("beams", "sensor", "fit_on", "scans", "geometry")
# What each reader accepts besides the path (anything else given is a ConfigError).
READER_OPTIONS = {
    "bag": ("topic", "layout", "metadata", "gt_topic", "columns"),
    "ouster": ("metadata",),
    "clouds": ("rows", "columns", "poses", "frequency_hz", "fit_scans", *RING_OPTIONS),
    "kitti": ("sequence", "rows", "columns", "poses", "frequency_hz", "fit_scans",
              *RING_OPTIONS),
}
# Query keys of a path string (``dataset?seq=00``) -> the option they set.
QUERY_OPTIONS = {"seq": "sequence", "sequence": "sequence", "signal_gain": "signal_gain",
                 "scans": "scans", "fit_on": "fit_on"}


def open_recording(
    path: str | Path,
    *,
    topic: str | None = None,
    layout: str | None = None,
    metadata: object = None,
    ground_truth: str | Path | None = None,
    gt_tolerance_s: float = 0.05,
    **options,
):
    """Open a recording of lidar scans; returns a :class:`~lidarenh.io.recording.Recording`.

    Args:
        path: a ROS1 bag, a ROS2 bag folder (or its .db3/.mcap), an Ouster .pcap/.osf, a
            folder of point cloud files, or one cloud file.
        topic, layout: for bags (see :func:`lidarenh.io.bags.read.open_bag`).
        metadata: Ouster metadata JSON for bags and pcaps.
        ground_truth: side file or folder of poses replacing the recording's own.
        gt_tolerance_s: largest gap between a scan stamp and the poses that consumers
            (and the cloud-folder reader) accept; kept as ``rec.gt_tolerance_s``.
        options: reader-specific (bags: gt_topic, columns; clouds: rows, columns,
            frequency_hz, fit_scans, beams, sensor, fit_on, scans, geometry; see
            :func:`lidarenh.io.clouds.folder.open_cloud_folder`); for every reader
            ``signal_gain``: multiply the signal channel by it (:mod:`lidarenh.io.gain`).

    Raises:
        LidarEnhError: no such path, an empty folder, content no reader knows, an option the
            reader does not take, or whatever the reader itself rejects.
    """
    path, query = split_query(path)
    if query:
        options = {**_query_options(path, query), **options}
    gain = options.pop("signal_gain", None)
    if gain is not None:
        gain = parse_gain(gain, path)
        rec = open_recording(path, topic=topic, layout=layout, metadata=metadata,
                             ground_truth=ground_truth, gt_tolerance_s=gt_tolerance_s, **options)
        return WithGain(rec, gain)
    kind = detect_kind(path)
    given = {"topic": topic, "layout": layout, "metadata": metadata, **options}
    given = {k: v for k, v in given.items() if v is not None}
    unknown = sorted(set(given) - set(READER_OPTIONS[kind]))
    if unknown:
        raise ConfigError(
            f"{path}: option {unknown[0]!r} does not apply to {_KIND_NAMES[kind]} "
            f"(it takes {', '.join(READER_OPTIONS[kind])})"
        )
    if kind == "bag":
        rec = open_bag(path, **given)
    elif kind == "ouster":
        rec = open_ouster(path, **given)
    else:
        if ground_truth is not None and "poses" in given:
            raise ConfigError(f"{path}: give ground_truth or poses, not both")
        if ground_truth is not None:
            given["poses"] = ground_truth
        if kind == "kitti":
            rec = open_kitti_odometry(path, gt_tolerance_s=gt_tolerance_s, **given)
        else:
            rec = open_cloud_folder(path, gt_tolerance_s=gt_tolerance_s, **given)
        rec.gt_tolerance_s = gt_tolerance_s
        return rec
    if ground_truth is not None:
        rec = WithGroundTruth(rec, Path(ground_truth))
    rec.gt_tolerance_s = gt_tolerance_s
    return rec


_KIND_NAMES = {"bag": "a ROS bag", "ouster": "an Ouster pcap/osf", "clouds": "point clouds",
               "kitti": "a KITTI odometry sequence"}


def _query_options(path: Path, query: dict[str, str]) -> dict[str, str]:
    """Reader options from a path's query (``?seq=00``); image-source keys are refused."""
    if set(query) & set(IMAGE_OPTIONS):
        raise not_a_recording(path)
    unknown = sorted(set(query) - set(QUERY_OPTIONS))
    if unknown:
        raise ConfigError(f"{path}: query key {unknown[0]!r} is not a reader option "
                          f"(known: {', '.join(QUERY_OPTIONS)})")
    return {QUERY_OPTIONS[k]: v for k, v in query.items()}


def detect_kind(path: Path) -> str:
    """"bag", "ouster" or "clouds" for `path`, from its content; raises for anything else."""
    if not path.exists():
        raise fail(path, EXPECTED, "no such file or folder")
    if path.is_dir():
        entries = list(path.iterdir())
        if not entries:
            raise fail(path, EXPECTED, "an empty folder")
        names = {p.name for p in entries}
        if "metadata.yaml" in names or any(p.suffix in (".db3", ".mcap") for p in entries):
            return "bag"

        if is_kitti_sequence(path):
            return "kitti"
        try:
            find_cloud_files(path)
        except LidarEnhError:
            if is_image_folder(path):
                raise not_a_recording(path) from None
            shown = ", ".join(sorted(names)[:5]) + (", ..." if len(names) > 5 else "")
            raise fail(path, EXPECTED, f"a folder holding only {shown}") from None
        return "clouds"
    try:
        with path.open("rb") as f:
            head = f.read(16)
    except OSError as exc:
        raise fail(path, EXPECTED, exc.strerror or "an unreadable file") from None
    suffix = path.suffix.lower()
    if head.startswith(b"#ROSBAG V2.0") or path.name == "metadata.yaml":
        return "bag"
    if head.startswith(b"SQLite format 3\x00") or head.startswith(b"\x89MCAP"):
        return "bag"
    if head[:4] in PCAP_MAGIC or b"OSF" in head:
        return "ouster"
    if suffix in CLOUD_SUFFIXES:
        return "clouds"
    expected = {
        ".bag": "a ROS1 bag starting with '#ROSBAG V2.0'",
        ".db3": "a ROS2 SQLite bag",
        ".mcap": "a ROS2 MCAP bag",
        ".pcap": "a pcap capture (libpcap or pcapng magic)",
        ".osf": "an Ouster OSF file",
    }.get(suffix, EXPECTED)
    raise fail(path, expected, describe_bytes(head, path.stat().st_size))


def describe_bytes(head: bytes, size: int) -> str:
    """A few words on what a file's first bytes look like (for error messages)."""
    if size == 0:
        return "an empty file"
    if head.startswith(b"#ROSBAG"):
        return f"ROS bag version {head[8:12].decode(errors='replace').strip()}"
    if head and all(32 <= b < 127 or b in (9, 10, 13) for b in head):
        return f"text starting {head.decode().splitlines()[0][:16]!r}"
    return f"{size} bytes of unknown content starting {head[:4].hex(' ')}"


class WithGroundTruth(WrappedRecording):
    """A recording whose poses come from a side file.

    A stamped file (TUM, TIERS csv) is used as it is; an unstamped one (KITTI, pose folder)
    must have one pose per scan and is stamped with the scans' ``stamp_ns`` on first use.
    """

    def __init__(self, recording, side_file: Path):
        super().__init__(recording)
        self.side_file = side_file
        fmt = detect_format(side_file) if side_file.exists() else None
        self._stamped = fmt in ("tum", "tiers")
        self._truth: Trajectory | None = read_trajectory(side_file) if self._stamped else None
        if not self._stamped:
            poses = read_trajectory(side_file)  # checks the file now, stamps later
            if len(poses) != len(recording):
                raise fail(side_file, f"one pose per scan ({len(recording)} scans)",
                           f"{len(poses)} poses")
            self._poses = poses.poses

    @property
    def ground_truth(self) -> Trajectory:
        if self._truth is None:
            stamps = [frame.stamp_ns for frame in self._recording]
            self._truth = Trajectory(stamps, self._poses, frame=str(self.side_file))
        return self._truth

    def describe(self) -> dict:
        facts = super().describe()
        facts["ground_truth"] = f"{self.side_file} (side file)"
        return facts
