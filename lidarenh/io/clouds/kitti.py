"""The KITTI odometry layout: a sequence's velodyne scans with poses in the LIDAR frame.

Layout (as the KITTI odometry benchmark ships it)::

    dataset/sequences/00/velodyne/000000.bin ...   float32 x y z remission, 16 bytes a point
    dataset/sequences/00/times.txt                 seconds from the sequence start, one a scan
    dataset/sequences/00/calib.txt                 P0..P3 and ``Tr:`` (lidar -> left camera)
    dataset/poses/00.txt                           poses of the LEFT CAMERA, 12 numbers a line

Open the sequence folder, or the ``dataset`` folder with a sequence
(``open_recording("dataset", sequence="00")``, or the path ``dataset?seq=00`` on the command
line). Remission becomes the signal channel (the cloud field is named ``intensity``); scans
are projected as any cloud folder (:mod:`lidarenh.io.clouds.folder`).

``poses/NN.txt`` holds P_i, camera i in the frame of camera 0. ``Tr`` maps lidar points into
the camera (x_cam = Tr x_lidar), so the lidar poses, lidar i in the frame of lidar 0, are
``T_i = Tr^-1 P_i Tr``. The same move applies to a folder of per-scan pose files that holds a
``calib.txt`` with ``Tr`` (:func:`lidarenh.io.clouds.kitti_calib.read_camera_pose_folder`).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from lidarenh.errors import ConfigError, fail
from lidarenh.io.clouds.folder import open_cloud_folder
from lidarenh.io.clouds.kitti_calib import CALIB_NAME, camera_poses_to_lidar, read_calib_tr
from lidarenh.io.frame import LidarFrame
from lidarenh.io.trajectory import Trajectory, read_trajectory


def is_kitti_sequence(path: Path) -> bool:
    """True for a KITTI odometry sequence folder (``velodyne/`` beside ``calib.txt``) or a
    ``dataset`` folder holding ``sequences/``."""
    if not path.is_dir():
        return False
    if (path / "velodyne").is_dir() and (path / CALIB_NAME).is_file():
        return True
    return (path / "sequences").is_dir() and any(_sequence_names(path / "sequences"))


def sequence_folder(path: Path, sequence: str | int | None) -> Path:
    """The sequence folder of `path` (a sequence folder, or ``dataset`` plus `sequence`)."""
    if (path / "velodyne").is_dir():
        if sequence is not None and _normal_name(sequence) != path.name:
            raise ConfigError(f"{path}: is sequence {path.name}; sequence {sequence!r} was asked")
        return path
    names = _sequence_names(path / "sequences")
    if sequence is None:
        if len(names) == 1:
            return path / "sequences" / names[0]
        raise ConfigError(f"{path}: holds KITTI sequences {', '.join(names)}; choose one with "
                          f"sequence= (or {path}?seq={names[0]})")
    name = _normal_name(sequence)
    if name not in names:
        raise fail(path, f"sequence {name} under sequences/", f"only {', '.join(names)}")
    return path / "sequences" / name


def _sequence_names(folder: Path) -> list[str]:
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if (p / "velodyne").is_dir())


def _normal_name(sequence: str | int) -> str:
    """``0``, ``"0"`` and ``"00"`` all name sequence ``00``."""
    text = str(sequence).strip()
    return f"{int(text):02d}" if text.isdigit() else text


class KittiOdometryRecording:
    """A KITTI odometry sequence: the cloud-folder recording of its ``velodyne/`` scans with
    ground truth in the lidar frame (implements Recording by delegation)."""

    def __init__(self, scans, sequence: Path, ground_truth: Trajectory | None, poses_note: str):
        self._scans = scans
        self.path = sequence
        self.sequence = sequence.name
        self.geometry = scans.geometry
        self.ground_truth = ground_truth
        self.poses_note = poses_note

    def __len__(self) -> int:
        return len(self._scans)

    def __getitem__(self, index: int) -> LidarFrame:
        return self._scans[index]

    def __iter__(self) -> Iterator[LidarFrame]:
        return iter(self._scans)

    def describe(self) -> dict:
        facts = dict(self._scans.describe())
        facts["format"] = f"KITTI odometry sequence {self.sequence} ({len(self)} velodyne scans)"
        facts["ground_truth"] = self.poses_note
        return facts

    def __getattr__(self, name: str):
        # Reader extras (files, stamps_ns, fields, ...) come from the cloud-folder recording.
        if name.startswith("__") or name == "_scans":
            raise AttributeError(name)
        return getattr(self._scans, name)


def open_kitti_odometry(path: str | Path, *, sequence: str | int | None = None,
                        **options) -> KittiOdometryRecording:
    """Open a KITTI odometry sequence (see the module docstring).

    Args:
        path: ``dataset/sequences/NN`` or ``dataset`` (then `sequence` picks one).
        sequence: ``"00"`` (or 0); needed when ``dataset`` holds several sequences.
        options: for :func:`lidarenh.io.clouds.folder.open_cloud_folder` (rows, columns,
            frequency_hz, fit_scans); ``poses`` replaces ``dataset/poses/NN.txt``, in the
            lidar frame as given, or False for none.

    Raises:
        LidarEnhError: an unknown sequence, a pose file whose count differs from the scans',
            a calib.txt without ``Tr``, or what the cloud-folder reader rejects.
    """
    seq = sequence_folder(Path(path), sequence)
    given_poses = options.pop("poses", None)
    scans = open_cloud_folder(seq, poses=given_poses if given_poses is not None else False,
                              **options)
    if given_poses is not None:
        return KittiOdometryRecording(scans, seq, scans.ground_truth,
                                      f"{given_poses} (given, taken as lidar poses)")
    pose_file = seq.parent.parent / "poses" / f"{seq.name}.txt"
    if not pose_file.is_file():
        return KittiOdometryRecording(scans, seq, None, f"none ({pose_file} is absent)")
    camera = read_trajectory(pose_file, "kitti").poses
    if len(camera) == scans.folder_scans:  # one a file: those of the scans held
        camera = camera[scans.numbers]
    if len(camera) != len(scans):
        raise fail(pose_file, f"one camera pose per scan ({len(scans)} scans in "
                   f"{seq / 'velodyne'})", f"{len(camera)} poses")
    tr = read_calib_tr(seq / CALIB_NAME)
    moved = f"{pose_file}: left-camera poses moved into the lidar frame by Tr of {CALIB_NAME}"
    truth = Trajectory(scans.stamps_ns, camera_poses_to_lidar(camera, tr), frame=moved)
    return KittiOdometryRecording(scans, seq, truth, f"{moved} ({len(truth)} poses)")
