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

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from lidarenh.errors import ConfigError, LidarEnhError, fail, warn
from lidarenh.io.clouds.files import CLOUD_SUFFIXES, cloud_xyz, read_cloud
from lidarenh.io.clouds.kitti_calib import read_camera_pose_folder
from lidarenh.io.clouds.quality import ScanWatch, cloud_returns, kept_percent
from lidarenh.io.clouds.scan_choice import hidden_damage, readable_scans, scan_selection
from lidarenh.io.clouds.stamps import scan_rate, scan_stamps
from lidarenh.io.clouds.to_frame import (
    RING_FIELDS,
    channel_fields,
    find_field,
    unorganized_frame,
)
from lidarenh.io.frame import CHANNELS, LidarFrame
from lidarenh.io.paths import natural_sorted
from lidarenh.io.recording import read_or_skip
from lidarenh.io.trajectory import Trajectory, detect_format, read_trajectory
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.models import beam_count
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
        self.skipped: list[tuple[Path, str]] = []  # (file, why) left out at opening
        self.numbers = list(range(len(files)))  # each scan's place among the folder's files
        self.folder_scans = len(files)  # cloud files in the folder, skipped ones included
        self.watch = ScanWatch(str(path))  # rows, kept, steps off of each scan made
        self._fields: tuple[str, ...] | None = None

    def __len__(self) -> int:
        return len(self.files)

    def __iter__(self) -> Iterator[LidarFrame]:
        """Every scan; one that cannot be read or projected is skipped with a warning."""
        for i in range(len(self)):
            frame = read_or_skip(self, i)
            if frame is not None:
                yield frame

    def skip(self, index: int, reason: str) -> None:
        """Scan `index` does not read or cannot become an image: listed in `skipped` with one
        warning naming the file and `reason` (once per file; the scan keeps its index)."""
        file = self.files[index]
        if any(f == file for f, _ in self.skipped):
            return
        reason = reason.removeprefix(f"{file}: ")
        self.skipped.append((file, reason))
        warn(f"{file}: scan skipped ({reason})")

    def drop_unreadable(self, indices=None, decode_only: bool = False) -> list[int]:
        """Read scans `indices` (None: all) and leave out of the recording those that do not
        read (`decode_only`) or cannot become images, each with :meth:`skip`'s warning; the
        others are renumbered. Returns the indices left out, as they were.

        Raises LidarEnhError when no scan is left."""
        bad = []
        for i in range(len(self)) if indices is None else indices:
            try:
                read_cloud(self.files[i]) if decode_only else self[i]
            except LidarEnhError as exc:
                self.skip(i, str(exc))
                bad.append(i)
        if bad:
            keep = [i for i in range(len(self)) if i not in set(bad)]
            if not keep:
                raise fail(self.path, "at least one readable scan",
                           f"{len(bad)} that do not read ({self.skipped[-1][1]})")
            self.files = [self.files[i] for i in keep]
            self.stamps_ns = self.stamps_ns[keep]
            self.numbers = [self.numbers[i] for i in keep]
            figures = self.watch.figures
            self.watch.figures = {new: figures[old] for new, old in enumerate(keep)
                                  if old in figures}
        return bad

    def __getitem__(self, index: int) -> LidarFrame:
        if not -len(self) <= index < len(self):
            raise IndexError(f"scan {index} of a recording with {len(self)} scans")
        index %= len(self)
        file = self.files[index]
        # The same frame builder as unorganized clouds in bags: channels and column times
        # from the cloud's fields, pixels by the recording's one geometry.
        frame = unorganized_frame(read_cloud(file), geometry=self.geometry,
                                  stamp_ns=int(self.stamps_ns[index]), source=str(file),
                                  index=index)
        self.watch.check(index, frame, file.name)  # one warning at the first broken scan
        return frame

    def fields(self) -> tuple[str, ...]:
        """Field names of the first cloud (all scans of a folder are assumed alike)."""
        if self._fields is None:
            self._fields = read_cloud(self.files[0]).dtype.names
        return self._fields

    def points_kept(self, scans: int = 5) -> str:
        """Share of the returns on a pixel (either layer of the image), on scans spread over
        the folder (and of the distinct points, when some are exact copies of others)."""
        shares, distinct = [], []
        for i in np.unique(np.linspace(0, len(self) - 1, min(scans, len(self))).round()):
            frame = read_or_skip(self, int(i))
            if frame is None:
                continue
            valid = cloud_returns(frame.points)[1]
            kept = 100.0 * frame.on_pixels().size
            shares.append(kept / max(1, valid.sum()))
            distinct.append(kept_percent(frame))
        text = (f"{min(shares):.1f}-{max(shares):.1f} % of the valid points on a pixel of "
                f"their own ({len(shares)} scans spread over the folder)")
        if max(distinct) - max(shares) >= 0.05:  # nuScenes sweeps: ~10 % exact copies
            text += f"; {min(distinct):.1f}-{max(distinct):.1f} % of the distinct points"
        return text

    def describe(self) -> dict:
        """Facts for ``lidarenh info``; the files whose damage only decoding shows are read
        first, and those that do not read are left out (counted as skipped)."""
        self.drop_unreadable([i for i, f in enumerate(self.files) if hidden_damage(f)],
                             decode_only=True)
        kept = self.points_kept()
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
            "skipped": (f"{len(self.skipped)} unreadable scan(s): "
                        + "; ".join(f"{f.name} ({why})" for f, why in self.skipped[:3])
                        + ("; ..." if len(self.skipped) > 3 else "")) if self.skipped else None,
            "geometry": f"{self.geometry.source} ({len(self.geometry.beam_altitude_deg)} beams, "
                        f"{self.geometry.beam_altitude_deg.min():.2f} .. "
                        f"{self.geometry.beam_altitude_deg.max():.2f} deg)",
            "fields": list(names),
            "channels_present": present,
            "channels_absent": [c for c in CHANNELS if c not in present],
            "stagger": "none (spherical projection: zero shift per row)",
            "rows_from": self.geometry.rows_from,
            "points_kept": kept,
            "ring_check": self.watch.summary(),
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
    fit_scans: int = 24,
    beams: int | None = None,
    sensor: str | dict | None = None,
    fit_on: object = None,
    scans: object = None,
    geometry: SensorGeometry | None = None,
) -> CloudFolderRecording:
    """Open a folder of point cloud files (or one cloud file) as a recording.

    Args:
        path: the folder (or a subfolder such as ``clouds/`` is looked for inside), or a
            single ``.pcd`` / ``.bin`` / ``.ply`` file.
        poses: ground-truth side file or per-scan pose folder; None looks beside the clouds
            (``POSE_NAMES`` in the folder and one level up); False means no ground truth.
        rows, columns: image size; None = estimated from the data (`rows` is the ring count).
        frequency_hz: scan rate for nominal stamps and column timestamps; None = from the
            scan stamps when the files have them (BALM keyframes: 2 Hz), else 10 Hz.
        gt_tolerance_s: how far a scan stamp may be from a stamped pose file's span.
        fit_scans: how many scans, spread over the fit scans, the ring fit uses.
        beams, sensor: the ring count, or the sensor that says it (a model name from
            :func:`lidarenh.sensor.models.beam_count`'s table, or ``{beams: N}`` /
            ``{model: name}``); the same as `rows`.
        fit_on: the scans the ring model (count, elevations, azimuth phases, width) is
            fitted on (:func:`scan_selection`: ``"0-34"``, a list, a range); None = all.
        scans: the scans the recording holds (the same forms), e.g. the other half.
        geometry: a ring model fitted elsewhere (another recording's ``.geometry``): no fit.

    Unreadable scan files (truncated, corrupt) are left out with one warning each and listed
    in ``rec.skipped``; a folder where no scan reads is an error.

    Raises:
        LidarEnhError: no such path, no cloud files, no readable one, or poses that do not
            match the scans.
    """
    path = Path(path)
    if not path.exists():
        raise fail(path, "a folder of point clouds or a cloud file", "no such path")
    rows = ring_count(path, rows, beams, sensor)
    cloud_dir, files = find_cloud_files(path)
    stamps, stamps_source = scan_stamps(cloud_dir, files, frequency_hz or 10.0)
    frequency_hz, rate_source = scan_rate(stamps, stamps_source, frequency_hz)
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
    readable, skipped = readable_scans(path, files)
    if geometry is None:
        fit = [i for i in scan_selection(fit_on, len(files), path, "fit_on") if i in readable]
        geometry, unread = fit_folder_geometry(path, [files[i] for i in fit], rows=rows,
                                               columns=columns, frequency_hz=frequency_hz,
                                               fit_scans=fit_scans)
        for file, why in unread:  # one warning a file: it is skipped, not read again
            warn(f"{file}: scan skipped ({why})")
            readable.discard(files.index(file))
        skipped += unread
    held = [i for i in scan_selection(scans, len(files), path, "scans") if i in readable]
    if not held:
        raise fail(path, "a scan to read", "none left of the scans asked for")
    rec = CloudFolderRecording(path, [files[i] for i in held], geometry, stamps[held],
                               stamps_source, ground_truth, str(pose_path or ""))
    rec.skipped, rec.numbers, rec.folder_scans = skipped, held, len(files)
    rec.rate_source = rate_source
    return rec


def ring_count(path: Path, rows: int | None, beams: int | None,
               sensor: str | dict | None) -> int | None:
    """The ring count the user named by `rows`, `beams` or `sensor` (None: estimated)."""
    named = {k: v for k, v in (("rows", rows), ("beams", beams),
                               ("sensor", None if sensor is None else beam_count(sensor)))
             if v is not None}
    if len(set(named.values())) > 1:
        shown = ", ".join(f"{k} {v}" for k, v in named.items())
        raise ConfigError(f"{path}: expected one ring count, found {shown}")
    count = next(iter(named.values()), None)
    if count is not None and not 1 <= int(count) <= 256:
        raise ConfigError(f"{path}: expected 1 to 256 beams, found {count}")
    return None if count is None else int(count)


def fit_folder_geometry(path: Path, files: list[Path], *, rows: int | None,
                        columns: int | None, frequency_hz: float,
                        fit_scans: int) -> tuple[SensorGeometry, list[tuple[Path, str]]]:
    """One geometry for the folder, its rings found on `fit_scans` scans spread over `files`
    (ring field, else firing order, else elevation rings that recur over the scans), and
    (file, why) of the files among them that do not read (left out of the fit)."""
    if not files:
        raise fail(path, "scans to fit the rings on", "none readable among those asked for")
    pick = np.unique(np.linspace(0, len(files) - 1, min(fit_scans, len(files))).round())
    sample, used, unread = [], [], []
    for i in pick.astype(int):
        try:
            sample.append(read_cloud(files[i]))
            used.append(i)
        except LidarEnhError as exc:
            unread.append((files[i], str(exc).removeprefix(f"{files[i]}: ")))
    if not sample:
        raise fail(path, "a readable scan to fit the rings on", "none")
    ring_name = find_field(sample[0].dtype.names, RING_FIELDS)
    ring = None
    if ring_name is not None and all(ring_name in s.dtype.names for s in sample):
        ring = [s[ring_name] for s in sample]
    xyz = [cloud_xyz(s, files[i]) for s, i in zip(sample, used, strict=True)]
    return fit_geometry(xyz, ring=ring, rows=rows, columns=columns, frequency_hz=frequency_hz,
                        where=str(path)), unread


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
