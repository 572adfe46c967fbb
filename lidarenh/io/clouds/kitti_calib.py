"""KITTI calibration and camera poses: ``Tr`` of a ``calib.txt`` and poses moved by it.

``poses/NN.txt`` holds P_i, camera i in the frame of camera 0. ``Tr`` maps lidar points into
the camera (x_cam = Tr x_lidar), so the lidar poses, lidar i in the frame of lidar 0, are
``T_i = Tr^-1 P_i Tr``. Both the KITTI odometry layout (:mod:`lidarenh.io.clouds.kitti`) and a
cloud folder's per-scan pose files with a ``calib.txt`` among them
(:mod:`lidarenh.io.clouds.folder`) use this module, which imports neither.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.errors import fail
from lidarenh.io.paths import natural_sorted
from lidarenh.io.trajectory import Trajectory, read_trajectory

CALIB_NAME = "calib.txt"


def read_calib_tr(path: Path) -> np.ndarray:
    """(4, 4) float64 ``Tr`` (lidar -> left camera) from a KITTI odometry ``calib.txt``.

    Raises:
        LidarEnhError: no such file, no ``Tr:`` line, or one without 12 numbers.
    """
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise fail(path, "a readable KITTI calib.txt", exc.strerror or "unreadable") from None
    keys = []
    for line in lines:
        key, sep, rest = line.partition(":")
        if not sep:
            continue
        keys.append(key.strip())
        if key.strip() in ("Tr", "Tr_velo_to_cam"):
            try:
                numbers = np.array([float(v) for v in rest.split()], dtype=np.float64)
            except ValueError:
                numbers = np.empty(0)
            if numbers.size != 12:
                raise fail(path, "12 numbers after 'Tr:'", f"{rest.strip()[:40]!r}")
            return np.vstack([numbers.reshape(3, 4), [0.0, 0.0, 0.0, 1.0]])
    found = f"only {', '.join(keys)}" if keys else "no 'KEY: numbers' lines"
    raise fail(path, "a 'Tr:' line (the lidar-to-camera transform, 12 numbers)", found)


def camera_poses_to_lidar(camera_poses: np.ndarray, tr: np.ndarray) -> np.ndarray:
    """(N, 4, 4) lidar poses ``Tr^-1 P Tr`` from (N, 4, 4) camera poses and (4, 4) ``Tr``."""
    return np.linalg.inv(tr) @ camera_poses @ tr


def read_camera_pose_folder(folder: Path) -> Trajectory:
    """Per-scan pose files of a camera (0.txt, 1.txt, ...) moved into the lidar frame with the
    ``Tr`` of the ``calib.txt`` among them; stamps are the scan numbers at 10 Hz (the caller
    re-stamps them with the scans')."""
    tr = read_calib_tr(folder / CALIB_NAME)

    files = natural_sorted(p for p in folder.iterdir()
                           if p.suffix.lower() == ".txt" and p.name != CALIB_NAME)
    if not files:
        raise fail(folder, "per-scan pose files (*.txt) beside calib.txt", "none")
    poses = np.concatenate([read_trajectory(f, "kitti").poses for f in files])
    stamps = np.round(np.arange(len(poses)) * 1e8).astype(np.int64)
    return Trajectory(stamps, camera_poses_to_lidar(poses, tr), frame=str(folder))
