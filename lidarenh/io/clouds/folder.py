"""A folder of point cloud files (one scan each) as a :class:`~lidarenh.io.recording.Recording`.

Layout it understands (the spinning/ data and KITTI-style exports)::

    scans/                      or  scans/clouds/  (also velodyne/, velodyne_points/data/, ...)
      0.pcd 1.pcd ... 10.pcd        sorted naturally, .pcd / .bin / .ply
    scans/poses/0.txt ...       one 3x4 or 4x4 pose per scan, or
    scans/poses.txt             KITTI (12 numbers a line), or a TUM / TIERS csv file

Every scan is projected with ONE geometry for the whole folder, fitted to a few scans spread
over the recording (ring medians when the clouds have a ``ring`` field, else the elevation
histogram), so all frames share rows and columns.

Scan stamps, in order of preference: a KITTI ``timestamps.txt`` (dates) or ``times.txt``
(seconds) beside the clouds or one folder up; file names that are stamps (seconds with a
decimal point, or integer ms / us / ns since the epoch); the earliest per-point time when the
clouds carry absolute ones (a ``timestamp`` field in seconds since the epoch, or integer ns;
every cloud is then read once at opening); else ``index / frequency_hz`` (10 Hz unless told),
i.e. nominal. Column timestamps come from a per-point time field (t, time,
timestamp, ...) when the clouds have one, else nominal: column m at m / (W * f).
Poses without stamps (KITTI, per-scan files) must number exactly one per scan; a stamped file
(TUM, TIERS) is matched by stamp, or one-to-one when the scans have only nominal stamps and the
counts agree.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.clouds.files import CLOUD_SUFFIXES, cloud_xyz, read_cloud
from lidarenh.io.clouds.kitti_calib import read_camera_pose_folder
from lidarenh.io.clouds.to_frame import (
    RING_FIELDS,
    TIME_FIELDS,
    channel_fields,
    find_field,
    unorganized_frame,
)
from lidarenh.io.frame import CHANNELS, LidarFrame
from lidarenh.io.paths import natural_sorted
from lidarenh.io.trajectory import Trajectory, detect_format, read_trajectory
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.projection import fit_geometry

CLOUD_SUBFOLDERS = ("clouds", "velodyne", "velodyne_points/data", "pointclouds", "pcd", "points",
                    "lidar")
POSE_NAMES = ("poses", "poses.txt", "poses_kitti.txt", "groundtruth.txt", "ground_truth.txt",
              "gt.txt", "trajectory.txt", "poses.tum", "groundtruth.csv", "ground_truth.csv")


class CloudFolderRecording:
    """Scans of a folder of point cloud files, as lidar images with a shared geometry."""

    rate_source = "given"  # where geometry.frequency_hz came from, for `lidarenh info`

    def __init__(self, path: Path, files: list[Path], geometry: SensorGeometry,
                 stamps_ns: np.ndarray, stamps_source: str,
                 ground_truth: Trajectory | None = None, poses_source: str = ""):
        self.path = path
        self.files = files
        self.geometry = geometry
        self.stamps_ns = stamps_ns
        self.stamps_source = stamps_source
        self.ground_truth = ground_truth
        self.poses_source = poses_source
        self._fields: tuple[str, ...] | None = None

    def __len__(self) -> int:
        return len(self.files)

    def __iter__(self) -> Iterator[LidarFrame]:
        for i in range(len(self)):
            yield self[i]

    def __getitem__(self, index: int) -> LidarFrame:
        if not -len(self) <= index < len(self):
            raise IndexError(f"scan {index} of a recording with {len(self)} scans")
        index %= len(self)
        file = self.files[index]
        # The same frame builder as unorganized clouds in bags: channels and column times
        # from the cloud's fields, pixels by the recording's one geometry.
        return unorganized_frame(read_cloud(file), geometry=self.geometry,
                                 stamp_ns=int(self.stamps_ns[index]), source=str(file),
                                 index=index)

    def fields(self) -> tuple[str, ...]:
        """Field names of the first cloud (all scans of a folder are assumed alike)."""
        if self._fields is None:
            self._fields = read_cloud(self.files[0]).dtype.names
        return self._fields

    def points_kept(self, scans: int = 3) -> str:
        """Share of valid points on a pixel of their own, on scans spread over the folder
        (and of the distinct points, when some are exact copies of others)."""
        shares, distinct = [], []
        for i in np.unique(np.linspace(0, len(self) - 1, min(scans, len(self))).round()):
            frame = self[int(i)]
            xyz = np.stack([frame.points[n] for n in "xyz"], axis=-1)
            valid = np.isfinite(xyz).all(axis=1) & (np.abs(xyz).sum(axis=1) > 0)
            kept = 100.0 * (frame.point_index >= 0).sum()
            shares.append(kept / max(1, valid.sum()))
            distinct.append(kept / max(1, len(np.unique(xyz[valid], axis=0))))
        text = (f"{min(shares):.1f}-{max(shares):.1f} % of the valid points on a pixel of "
                f"their own ({len(shares)} scans spread over the folder)")
        if max(distinct) - max(shares) >= 0.05:  # nuScenes sweeps: ~10 % exact copies
            text += f"; {min(distinct):.1f}-{max(distinct):.1f} % of the distinct points"
        return text

    def describe(self) -> dict:
        """Facts for ``lidarenh info``."""
        names = self.fields()
        present = ["range"] + [c for c, f in channel_fields(names).items() if f is not None]
        gt = self.ground_truth
        return {
            "format": f"folder of {len(self)} {self.files[0].suffix} point clouds",
            "layout": "unorganized clouds, spherical projection",
            "path": str(self.path),
            "sensor": self.geometry.model,
            "shape": [self.geometry.H, self.geometry.W],
            "frequency_hz": self.geometry.frequency_hz,
            "scans": len(self),
            "geometry": f"{self.geometry.source} ({len(self.geometry.beam_altitude_deg)} beams, "
                        f"{self.geometry.beam_altitude_deg.min():.2f} .. "
                        f"{self.geometry.beam_altitude_deg.max():.2f} deg)",
            "fields": list(names),
            "channels_present": present,
            "channels_absent": [c for c in CHANNELS if c not in present],
            "stagger": "none (spherical projection: zero shift per row)",
            "rows_from": self.geometry.rows_from,
            "points_kept": self.points_kept(),
            "stamps": self.stamps_source,
            "scan_rate": f"{self.geometry.frequency_hz:g} Hz ({self.rate_source})",
            "ground_truth": None if gt is None else f"{self.poses_source} ({len(gt)} poses)",
            "topics": None,
        }


def open_cloud_folder(
    path: str | Path,
    *,
    poses: str | Path | bool | None = None,
    rows: int | None = None,
    columns: int | None = None,
    frequency_hz: float | None = None,
    gt_tolerance_s: float = 0.05,
    fit_scans: int = 12,
) -> CloudFolderRecording:
    """Open a folder of point cloud files (or one cloud file) as a recording.

    Args:
        path: the folder (or a subfolder such as ``clouds/`` is looked for inside), or a
            single ``.pcd`` / ``.bin`` / ``.ply`` file.
        poses: ground-truth side file or per-scan pose folder; None looks beside the clouds
            (``POSE_NAMES`` in the folder and one level up); False means no ground truth.
        rows, columns: image size; None = estimated from the data.
        frequency_hz: scan rate for nominal stamps and column timestamps; None = from the
            scan stamps when the files have them (BALM keyframes: 2 Hz), else 10 Hz.
        gt_tolerance_s: how far a scan stamp may be from a stamped pose file's span.
        fit_scans: how many scans, spread over the folder, the beam fit uses.

    Raises:
        LidarEnhError: no such path, no cloud files, an unreadable cloud, or poses that do not
            match the scans.
    """
    path = Path(path)
    if not path.exists():
        raise fail(path, "a folder of point clouds or a cloud file", "no such path")
    cloud_dir, files = find_cloud_files(path)
    stamps, stamps_source = _scan_stamps(cloud_dir, files, frequency_hz or 10.0)
    frequency_hz, rate_source = _scan_rate(stamps, stamps_source, frequency_hz)
    geometry = fit_folder_geometry(path, files, rows=rows, columns=columns,
                                   frequency_hz=frequency_hz, fit_scans=fit_scans)
    if poses is False:
        pose_path = None
    else:
        pose_path = Path(poses) if poses is not None else find_poses(path, cloud_dir)
    ground_truth = None
    if pose_path is not None:
        ground_truth, matched = _match_poses(pose_path, stamps, stamps_source, gt_tolerance_s,
                                             frequency_hz)
        if matched is not stamps:
            stamps, stamps_source = matched, f"from the stamps of {pose_path.name}"
    rec = CloudFolderRecording(path, files, geometry, stamps, stamps_source, ground_truth,
                               str(pose_path or ""))
    rec.rate_source = rate_source
    return rec


def fit_folder_geometry(path: Path, files: list[Path], *, rows: int | None,
                        columns: int | None, frequency_hz: float,
                        fit_scans: int) -> SensorGeometry:
    """One geometry for the folder, its rings found on `fit_scans` scans spread over it
    (ring field, else firing order, else elevation rings that recur over the scans)."""
    pick = np.unique(np.linspace(0, len(files) - 1, min(fit_scans, len(files))).round())
    sample = [read_cloud(files[int(i)]) for i in pick]
    ring_name = find_field(sample[0].dtype.names, RING_FIELDS)
    ring = None
    if ring_name is not None and all(ring_name in s.dtype.names for s in sample):
        ring = [s[ring_name] for s in sample]
    xyz = [cloud_xyz(s, files[int(i)]) for s, i in zip(sample, pick, strict=True)]
    return fit_geometry(xyz, ring=ring, rows=rows, columns=columns, frequency_hz=frequency_hz,
                        where=str(path))


def _scan_rate(stamps: np.ndarray, stamps_source: str,
               given_hz: float | None) -> tuple[float, str]:
    """(scans per second, where it came from): given, else the median stamp gap, else 10."""
    if given_hz is not None:
        return float(given_hz), "given"
    if stamps_source.startswith("nominal") or len(stamps) < 2:
        return 10.0, "nominal, the scans carry no stamps"
    gap_s = float(np.median(np.diff(stamps))) * 1e-9
    if gap_s <= 0:
        return 10.0, "nominal, the stamps do not advance"
    return round(1.0 / gap_s, 2), "from the scan stamps"


def find_cloud_files(path: Path) -> tuple[Path, list[Path]]:
    """The folder holding the clouds and its cloud files, naturally sorted."""
    if path.is_file():
        if path.suffix.lower() not in CLOUD_SUFFIXES:
            raise fail(path, "a point cloud file (.pcd, .bin, .ply)", f"suffix {path.suffix!r}")
        return path.parent, [path]
    candidates = [path, *(path / sub for sub in CLOUD_SUBFOLDERS)]
    candidates += sorted(p for p in path.iterdir() if p.is_dir() and p not in candidates)
    for folder in candidates:
        if folder.is_dir():
            files = [p for p in folder.iterdir()
                     if p.is_file() and p.suffix.lower() in CLOUD_SUFFIXES]
            if files:
                return folder, natural_sorted(files)
    entries = sorted(p.name for p in path.iterdir())
    if not entries:
        raise fail(path, "point cloud files (.pcd, .bin, .ply)", "an empty folder")
    shown = ", ".join(entries[:5]) + (", ..." if len(entries) > 5 else "")
    raise fail(path, "point cloud files (.pcd, .bin, .ply)", f"only {shown}")


def find_poses(path: Path, cloud_dir: Path) -> Path | None:
    """The first ground-truth file or pose folder named in ``POSE_NAMES`` beside the clouds."""
    for folder in dict.fromkeys([cloud_dir, path if path.is_dir() else cloud_dir,
                                 cloud_dir.parent]):
        for name in POSE_NAMES:
            candidate = folder / name
            if candidate.is_file() or (candidate.is_dir() and any(candidate.glob("*.txt"))):
                return candidate
    return None


def _scan_stamps(cloud_dir: Path, files: list[Path], frequency_hz: float):
    """(N,) int64 scan stamps and a phrase saying where they came from."""
    for folder in (cloud_dir, cloud_dir.parent):
        for name in ("timestamps.txt", "times.txt"):
            side = folder / name
            if side.is_file():
                stamps = _read_stamp_file(side)
                if len(stamps) != len(files):
                    raise fail(side, f"one stamp per scan ({len(files)})", f"{len(stamps)} stamps")
                return stamps, f"from {side.name}"
    from_names = [_stamp_from_name(f.stem) for f in files]
    if all(s is not None for s in from_names):
        stamps = np.array(from_names, dtype=np.int64)
        if len(stamps) == 1 or np.all(np.diff(stamps) > 0):
            return stamps, "from the file names"
    first = _absolute_point_time_ns(read_cloud(files[0]))
    if first is not None:
        stamps = np.array([first] + [_absolute_point_time_ns(read_cloud(f)) or 0
                                     for f in files[1:]], dtype=np.int64)
        if len(stamps) == 1 or np.all(np.diff(stamps) > 0):
            return stamps, "from the earliest per-point time of each cloud"
    nominal = np.round(np.arange(len(files)) * (1e9 / frequency_hz)).astype(np.int64)
    return nominal, f"nominal (index / {frequency_hz:g} Hz; the files carry no stamps)"


def _absolute_point_time_ns(points: np.ndarray) -> int | None:
    """Earliest per-point time (ns since the epoch) when the cloud's time field is absolute
    (integer ns or float seconds after 1973, as Hesai and Livox exports write); else None."""
    for name in (n for n in TIME_FIELDS if n in (points.dtype.names or ())):
        values = points[name]
        if values.dtype.shape != () or len(values) == 0:
            continue
        if values.dtype.kind in "iu":
            earliest = int(values.min())
            if earliest > 10**17:
                return earliest
            continue
        finite = values[np.isfinite(values)].astype(np.float64)
        if finite.size and finite.min() > 1e8:
            return int(round(float(finite.min()) * 1e9))
    return None


def _read_stamp_file(path: Path) -> np.ndarray:
    """KITTI raw ``2011-09-26 13:02:25.964389445`` lines or KITTI odometry seconds."""
    stamps = []
    for line in path.read_text().split("\n"):
        line = line.strip()
        if not line:
            continue
        try:
            if "-" in line[1:] and ":" in line:
                day, _, frac = line.partition(".")
                base = dt.datetime.strptime(day, "%Y-%m-%d %H:%M:%S")
                base = base.replace(tzinfo=dt.timezone.utc)
                stamps.append(int(base.timestamp()) * 10**9 + int((frac + "0" * 9)[:9]))
            else:
                stamps.append(int(round(float(line) * 1e9)))
        except ValueError:
            raise fail(path, "one stamp per line (seconds or a date)", f"{line[:40]!r}") from None
    return np.array(stamps, dtype=np.int64)


def _stamp_from_name(stem: str) -> int | None:
    """ns since the epoch if the file name is a stamp: 1634567890.123 (s) or 13/16/19 digits."""
    if stem.isdigit():
        scale = {13: 10**6, 16: 10**3, 19: 1}.get(len(stem))
        return int(stem) * scale if scale else None
    whole, dot, frac = stem.partition(".")
    if dot and whole.isdigit() and frac.isdigit() and len(whole) == 10:
        return int(whole) * 10**9 + int((frac + "0" * 9)[:9])
    return None


def _match_poses(pose_path: Path, stamps: np.ndarray, stamps_source: str, tolerance_s: float,
                 frequency_hz: float) -> tuple[Trajectory, np.ndarray]:
    """Ground truth for the scans and the (possibly updated) scan stamps."""
    if pose_path.is_dir() and (pose_path / "calib.txt").is_file():
        # KITTI-style camera poses: moved into the lidar frame with the calib's Tr.
        trajectory = read_camera_pose_folder(pose_path)
    else:
        trajectory = read_trajectory(pose_path, stamps_ns=None, frequency_hz=frequency_hz)
    stamped = not (pose_path.is_dir() or _is_unstamped(pose_path))
    if not stamped:
        if len(trajectory) != len(stamps):
            raise fail(pose_path, f"one pose per scan ({len(stamps)} scans)",
                       f"{len(trajectory)} poses")
        return Trajectory(stamps, trajectory.poses, frame=str(pose_path)), stamps
    if stamps_source.startswith("nominal") and len(trajectory) == len(stamps):
        # Scans without stamps, one stamped pose each: the poses date the scans.
        return trajectory, trajectory.stamps_ns.copy()
    try:
        trajectory.at(stamps, tolerance_s)
    except LidarEnhError as exc:
        raise LidarEnhError(f"{pose_path}: poses do not cover the scans ({exc})") from None
    return trajectory, stamps


def _is_unstamped(path: Path) -> bool:
    """True for KITTI-style files (12 or 16 numbers a line, or a 3-4 line matrix)."""
    return detect_format(path) == "kitti"
