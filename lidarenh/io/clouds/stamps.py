"""When each scan of a cloud folder was taken, and the folder's scan rate.

Scan stamps, in order of preference: a KITTI ``timestamps.txt`` (dates) or ``times.txt``
(seconds) beside the clouds or one folder up; file names that are stamps (seconds with a
decimal point, or integer ms / us / ns since the epoch); the earliest per-point time when the
clouds carry absolute ones; else ``index / frequency_hz``, i.e. nominal.
"""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.clouds.files import read_cloud
from lidarenh.io.clouds.to_frame import TIME_FIELDS


def scan_rate(stamps: np.ndarray, stamps_source: str,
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


def scan_stamps(cloud_dir: Path, files: list[Path], frequency_hz: float):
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
    first = _absolute_point_time_ns(files[0])
    if first is not None:
        stamps = np.array([first] + [_absolute_point_time_ns(f) or 0 for f in files[1:]],
                          dtype=np.int64)
        if len(stamps) == 1 or np.all(np.diff(stamps) > 0):
            return stamps, "from the earliest per-point time of each cloud"
    nominal = np.round(np.arange(len(files)) * (1e9 / frequency_hz)).astype(np.int64)
    return nominal, f"nominal (index / {frequency_hz:g} Hz; the files carry no stamps)"


def _absolute_point_time_ns(file: Path) -> int | None:
    """Earliest per-point time (ns since the epoch) when the cloud's time field is absolute
    (integer ns or float seconds after 1973, as Hesai and Livox exports write); else None
    (also for a file that does not read: the reader skips it later, with a warning)."""
    try:
        points = read_cloud(file)
    except LidarEnhError:
        return None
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
