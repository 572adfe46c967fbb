"""Single point-cloud files (.pcd, KITTI .bin, .ply).

:func:`read_cloud` returns the file's points as a (N,) numpy structured array with the file's
own field names (``x``, ``y``, ``z`` and whatever else it has, e.g. ``intensity``, ``ring``,
``rgb``). A folder of such files becomes a recording of lidar images in
:mod:`lidarenh.io.clouds.folder`, which builds on this module (not the other way round).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.clouds.pcd import pcd_problem, read_pcd
from lidarenh.io.clouds.ply import read_ply

CLOUD_SUFFIXES = (".pcd", ".bin", ".ply")
KITTI_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4")])


def read_cloud(path: str | Path) -> np.ndarray:
    """Read one point cloud file, chosen by suffix.

    Args:
        path: a ``.pcd`` (ascii, binary or binary_compressed), a KITTI ``.bin`` (float32
            x, y, z, intensity per point) or a ``.ply`` (ascii or binary, either endianness).

    Returns:
        (N,) structured array with the file's fields (native byte order).

    Raises:
        LidarEnhError: missing, unreadable, truncated or corrupt file, or an unknown suffix.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in CLOUD_SUFFIXES:
        raise fail(path, "a point cloud file (.pcd, .bin, .ply)", f"suffix {suffix or 'none'!r}")
    if not path.is_file():
        raise fail(path, "a point cloud file", "no such file")
    try:
        if suffix == ".pcd":
            return read_pcd(path)
        if suffix == ".ply":
            return read_ply(path)
        return read_kitti_bin(path)
    except OSError as exc:
        found = exc.strerror or type(exc).__name__
        raise fail(path, "a readable point cloud file", found) from None


def cloud_problem(path: str | Path) -> str | None:
    """Why a cloud file cannot be whole, from its size and header alone (no point is read),
    or None: empty, unreadable, a KITTI .bin not of 16-byte points, a PCD whose binary data
    is shorter than its header says. Other damage shows when the file is read."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size == 0:
            return "an empty file"
        if path.suffix.lower() == ".bin":
            return None if size % KITTI_DTYPE.itemsize == 0 else \
                f"{size} bytes, not a multiple of 16 (a truncated KITTI .bin)"
        if path.suffix.lower() == ".pcd":
            return pcd_problem(path, size)
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    except LidarEnhError as exc:
        return str(exc).partition(": ")[2] or str(exc)
    return None


def read_kitti_bin(path: str | Path) -> np.ndarray:
    """KITTI velodyne scan: consecutive float32 (x, y, z, intensity), 16 bytes per point."""
    path = Path(path)
    size = path.stat().st_size
    if size % KITTI_DTYPE.itemsize:
        raise fail(path, "a KITTI .bin of 16-byte points (float32 x y z intensity)",
                   f"{size} bytes, not a multiple of 16")
    return np.fromfile(path, dtype=KITTI_DTYPE)


def cloud_xyz(points: np.ndarray, where: str | Path = "cloud") -> np.ndarray:
    """(N, 3) float64 xyz of a structured cloud; raises if it lacks x, y or z."""
    names = points.dtype.names or ()
    missing = [n for n in "xyz" if n not in names]
    if missing:
        raise LidarEnhError(
            f"{where}: expected point fields x, y, z, found {', '.join(names) or 'no fields'}"
        )
    return np.stack([np.asarray(points[n], dtype=np.float64) for n in "xyz"], axis=-1)
