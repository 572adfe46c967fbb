"""`Trajectory`: timestamped 4x4 poses, associated to scans by nearest stamp with slerp."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.paths import natural_sorted


@dataclass
class Trajectory:
    """Poses of the sensor in a fixed world frame.

    Attributes:
        stamps_ns: (N,) int64 nanoseconds, strictly increasing.
        poses: (N, 4, 4) float64 homogeneous transforms world <- sensor, metres.
        frame: free-text name of what the poses describe (e.g. the topic they came from).
    """

    stamps_ns: np.ndarray
    poses: np.ndarray
    frame: str = ""

    def __post_init__(self) -> None:
        self.stamps_ns = np.asarray(self.stamps_ns, dtype=np.int64).reshape(-1)
        self.poses = np.asarray(self.poses, dtype=np.float64).reshape(-1, 4, 4)
        if len(self.stamps_ns) != len(self.poses):
            raise LidarEnhError(
                f"trajectory {self.frame!r}: {len(self.stamps_ns)} stamps but "
                f"{len(self.poses)} poses"
            )
        if len(self.stamps_ns) > 1 and np.any(np.diff(self.stamps_ns) < 0):
            order = np.argsort(self.stamps_ns, kind="stable")
            self.stamps_ns, self.poses = self.stamps_ns[order], self.poses[order]
        self._drop_repeated_stamps()

    def _drop_repeated_stamps(self) -> None:
        """Keep one pose per stamp (interpolation needs strictly increasing stamps).

        A stamp written twice with the same pose (a republished message) is kept once; the
        same stamp with two different poses is ambiguous and refused in one sentence.
        """
        if len(self.stamps_ns) < 2:
            return
        repeat = np.flatnonzero(np.diff(self.stamps_ns) == 0) + 1  # the later of each pair
        if len(repeat) == 0:
            return
        differ = [i for i in repeat if not np.allclose(self.poses[i], self.poses[i - 1],
                                                       rtol=0.0, atol=1e-9)]
        if differ:
            i = differ[0]
            raise LidarEnhError(
                f"{self.frame or 'trajectory'}: expected one pose per stamp, found "
                f"{len(differ)} stamp(s) with two different poses, the first at "
                f"{_ns_to_seconds_text(int(self.stamps_ns[i]))} s"
            )
        keep = np.ones(len(self.stamps_ns), bool)
        keep[repeat] = False
        self.stamps_ns, self.poses = self.stamps_ns[keep], self.poses[keep]

    def __len__(self) -> int:
        return len(self.stamps_ns)

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) translations in metres."""
        return self.poses[:, :3, 3]

    def at(self, stamps_ns: np.ndarray | list[int], tolerance_s: float = 0.05) -> np.ndarray:
        """Poses at `stamps_ns`, interpolated (linear translation, slerp rotation).

        A stamp inside the trajectory's span is interpolated between its neighbours; a stamp
        outside it is given the nearest pose when that is within `tolerance_s`. Raises
        LidarEnhError if any stamp is farther than `tolerance_s` from the trajectory.

        Returns:
            (M, 4, 4) float64 poses.
        """
        query = np.asarray(stamps_ns, dtype=np.int64).reshape(-1)
        if len(self) == 0:
            raise LidarEnhError(f"trajectory {self.frame!r} has no poses")
        tol = int(round(tolerance_s * 1e9))
        nearest = self._nearest_gap(query)
        inside = (query >= self.stamps_ns[0]) & (query <= self.stamps_ns[-1])
        bad = (~inside) & (nearest > tol)
        if bad.any():
            first = int(query[bad][0])
            raise LidarEnhError(
                f"ground truth {self.frame!r} spans {self.stamps_ns[0] * 1e-9:.3f}-"
                f"{self.stamps_ns[-1] * 1e-9:.3f} s but scan stamp {first * 1e-9:.3f} s is "
                f"{nearest[bad][0] * 1e-9:.3f} s from it (tolerance {tolerance_s} s)"
            )
        out = np.empty((len(query), 4, 4))
        clipped = np.clip(query, self.stamps_ns[0], self.stamps_ns[-1])
        if len(self) == 1:
            out[:] = self.poses[0]
            return out
        t = (self.stamps_ns - self.stamps_ns[0]).astype(np.float64)
        q = (clipped - self.stamps_ns[0]).astype(np.float64)
        slerp = Slerp(t, Rotation.from_matrix(self.poses[:, :3, :3]))
        out[:] = np.eye(4)
        out[:, :3, :3] = slerp(q).as_matrix()
        for axis in range(3):
            out[:, axis, 3] = np.interp(q, t, self.poses[:, axis, 3])
        return out

    def _nearest_gap(self, query: np.ndarray) -> np.ndarray:
        """(M,) int64 ns from each query stamp to the nearest trajectory stamp."""
        pos = np.searchsorted(self.stamps_ns, query)
        lo = np.clip(pos - 1, 0, len(self) - 1)
        hi = np.clip(pos, 0, len(self) - 1)
        return np.minimum(np.abs(query - self.stamps_ns[lo]), np.abs(self.stamps_ns[hi] - query))

    def relative(self, i: int, j: int) -> np.ndarray:
        """(4, 4) pose of scan j in the frame of scan i: inv(T_i) @ T_j."""
        return np.linalg.inv(self.poses[i]) @ self.poses[j]


# --- side files ----------------------------------------------------------------------------
# TUM: "t x y z qx qy qz qw" (seconds); KITTI: 12 numbers per line (3x4 row-major, no stamps);
# TIERS csv: header "t, x, y, z, roll, pitch, yaw, qx, qy, qz, qw," (trailing comma), columns
# found by name; a folder with one 3x4 or 4x4 text file per scan (0.txt, 1.txt, ...).
FORMATS = ("tum", "kitti", "tiers", "folder")


def read_trajectory(
    path: str | Path,
    format: str | None = None,  # noqa: A002 - the natural name for a file format
    *,
    stamps_ns: np.ndarray | None = None,
    frequency_hz: float = 10.0,
) -> Trajectory:
    """Read poses from a TUM, KITTI or TIERS csv file, or a one-file-per-scan folder.

    Args:
        path: the file or folder.
        format: one of ``FORMATS``; None picks by content (a folder -> "folder", a csv with
            a header -> "tiers", 8 numbers per line -> "tum", 12 -> "kitti").
        stamps_ns: (N,) stamps for the formats that have none (KITTI, folder); default
            ``index / frequency_hz`` seconds.
        frequency_hz: scan rate for the default stamps.

    Raises:
        LidarEnhError: missing file, unknown format, malformed line or stamp count mismatch.
    """
    path = Path(path)
    if not path.exists():
        raise fail(path, "a trajectory file (TUM, KITTI, TIERS csv) or pose folder", "no such path")
    fmt = format or detect_format(path)
    if fmt not in FORMATS:
        raise fail(path, f"a trajectory format in {', '.join(FORMATS)}", f"format {fmt!r}")
    if fmt == "tum":
        stamps, poses = _read_tum(path)
    elif fmt == "tiers":
        stamps, poses = _read_tiers(path)
    else:
        poses = _read_pose_folder(path) if fmt == "folder" else _read_kitti(path)
        stamps = _index_stamps(path, len(poses), stamps_ns, frequency_hz)
    if len(poses) == 0:
        raise fail(path, "at least one pose", "none")
    return Trajectory(stamps, poses, frame=str(path))


def write_tum(trajectory: Trajectory, path: str | Path) -> Path:
    """Write `trajectory` as TUM lines ``t x y z qx qy qz qw`` (exact ns stamps)."""
    path = Path(path)
    quats = Rotation.from_matrix(trajectory.poses[:, :3, :3]).as_quat()  # (N, 4) x y z w
    lines = []
    for stamp, pose, quat in zip(trajectory.stamps_ns, trajectory.poses, quats, strict=True):
        numbers = " ".join(f"{v:.17g}" for v in (*pose[:3, 3], *quat))
        lines.append(f"{_ns_to_seconds_text(int(stamp))} {numbers}\n")
    path.write_text("".join(lines))
    return path


def write_kitti(trajectory: Trajectory, path: str | Path) -> Path:
    """Write `trajectory` as KITTI lines: the top 3x4 of each pose, row-major (no stamps)."""
    path = Path(path)
    rows = trajectory.poses[:, :3, :].reshape(-1, 12)
    path.write_text("".join(" ".join(f"{v:.17g}" for v in row) + "\n" for row in rows))
    return path


def detect_format(path: str | Path) -> str:
    """The trajectory format of `path` by content: a folder, a csv header, numbers per line."""
    path = Path(path)
    if path.is_dir():
        return "folder"
    for line in _data_lines(path):
        if any(c.isalpha() and c not in "eE" for c in line.replace("nan", "")):
            return "tiers"  # a csv header naming the columns
        count = len(line.replace(",", " ").split())
        if count == 8:
            return "tum"
        if count in (12, 16):
            return "kitti"
        raise fail(path, "8 (TUM) or 12 (KITTI) numbers per line, or a csv with a header",
                   f"{count} values")
    raise fail(path, "a trajectory with at least one pose", "an empty file")


def _data_lines(path: Path) -> list[str]:
    """Non-empty lines that are not # comments."""
    try:
        text = path.read_text(errors="replace")
    except OSError as exc:
        found = exc.strerror or "an unreadable file"
        raise fail(path, "a readable trajectory file", found) from None
    return [s for s in (line.strip() for line in text.splitlines()) if s and not s.startswith("#")]


def _numbers(path: Path, line: str, number: int, expected: int) -> np.ndarray:
    """Floats of one line, checked for the expected count."""
    try:
        values = np.array([float(v) for v in line.replace(",", " ").split()])
    except ValueError:
        raise fail(path, f"numbers on line {number}", f"{line[:40]!r}") from None
    if len(values) != expected:
        raise fail(path, f"{expected} numbers on line {number}", f"{len(values)}")
    return values


def _read_tum(path: Path) -> tuple[np.ndarray, np.ndarray]:
    lines = _data_lines(path)
    table = np.array([_numbers(path, s, i + 1, 8) for i, s in enumerate(lines)]).reshape(-1, 8)
    stamps = np.array([_seconds_text_to_ns(s.replace(",", " ").split()[0]) for s in lines])
    return stamps, _poses_from_quaternions(path, table[:, 1:4], table[:, 4:8])


def _read_tiers(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """CSV with a header naming the columns; t in seconds (or ns when > 1e14)."""
    lines = _data_lines(path)
    header = [h.strip().lower().lstrip("#").strip() for h in lines[0].split(",")] if lines else []
    names = {"t": ("t", "time", "timestamp", "stamp", "%time", "field.header.stamp")}
    columns = {}
    for key in ("t", "x", "y", "z", "qx", "qy", "qz", "qw"):
        for alias in names.get(key, (key,)):
            if alias in header:
                columns[key] = header.index(alias)
                break
        else:
            raise fail(path, f"a csv header with column {key!r} (t, x, y, z, qx, qy, qz, qw)",
                       f"columns {', '.join(h for h in header if h) or 'none'}")
    stamps, rows = [], []
    for number, line in enumerate(lines[1:], start=2):
        cells = [c.strip() for c in line.split(",")]
        try:
            rows.append([float(cells[columns[k]]) for k in ("x", "y", "z", "qx", "qy", "qz", "qw")])
            t = cells[columns["t"]]
            stamps.append(int(t) if t.isdigit() and float(t) > 1e14 else _seconds_text_to_ns(t))
        except (IndexError, ValueError):
            raise fail(path, f"a csv row of numbers on line {number}", f"{line[:40]!r}") from None
    table = np.array(rows, dtype=np.float64).reshape(-1, 7)
    poses = _poses_from_quaternions(path, table[:, :3], table[:, 3:])
    return np.array(stamps, dtype=np.int64), poses


def _read_kitti(path: Path) -> np.ndarray:
    """One pose per line (12 numbers), or a single 3x4 / 4x4 matrix over 3-4 lines."""
    lines = _data_lines(path)
    counts = {len(s.replace(",", " ").split()) for s in lines}
    if counts == {4} and len(lines) in (3, 4):
        return _matrix(path, np.array([_numbers(path, s, i + 1, 4) for i, s in enumerate(lines)]))
    if counts == {16} and len(lines) == 1:
        return _matrix(path, _numbers(path, lines[0], 1, 16))
    table = np.array([_numbers(path, s, i + 1, 12) for i, s in enumerate(lines)])
    return np.stack([_matrix(path, row)[0] for row in table]) if len(table) else np.empty((0, 4, 4))


def _read_pose_folder(path: Path) -> np.ndarray:
    """One text file per scan, naturally sorted (0.txt, 1.txt, ..., 10.txt)."""
    files = natural_sorted(p for p in path.iterdir() if p.suffix.lower() == ".txt")
    if not files:
        raise fail(path, "a folder of per-scan pose files (*.txt)", "no .txt files")
    return np.concatenate([_read_kitti(f) for f in files])


def _matrix(path: Path, numbers: np.ndarray) -> np.ndarray:
    """(1, 4, 4) pose from 12 (3x4) or 16 (4x4) row-major numbers."""
    numbers = np.asarray(numbers, dtype=np.float64).reshape(-1)
    pose = np.eye(4)
    pose[: len(numbers) // 4] = numbers.reshape(-1, 4)
    if not np.isfinite(pose).all():
        raise fail(path, "finite pose matrices", "NaN or inf")
    return pose[None]


def _poses_from_quaternions(path: Path, xyz: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """(N, 4, 4) from translations (N, 3) and quaternions (N, 4) x y z w."""
    norm = np.linalg.norm(quat, axis=1)
    if np.any(~np.isfinite(norm) | (norm < 1e-9)):
        raise fail(path, "unit quaternions qx qy qz qw", "a zero or non-finite quaternion")
    poses = np.tile(np.eye(4), (len(xyz), 1, 1))
    if len(xyz):
        poses[:, :3, :3] = Rotation.from_quat(quat / norm[:, None]).as_matrix()
        poses[:, :3, 3] = xyz
    return poses


def _index_stamps(path: Path, count: int, stamps_ns, frequency_hz: float) -> np.ndarray:
    """Given stamps (checked for count) or ``index / frequency_hz``."""
    if stamps_ns is None:
        return np.round(np.arange(count) * (1e9 / frequency_hz)).astype(np.int64)
    stamps_ns = np.asarray(stamps_ns, dtype=np.int64).reshape(-1)
    if len(stamps_ns) != count:
        raise fail(path, f"one pose per stamp ({len(stamps_ns)})", f"{count} poses")
    return stamps_ns


def _seconds_text_to_ns(text: str) -> int:
    """Exact ns of a decimal seconds string ("1634567890.123456789"); floats as a fallback."""
    text = text.strip()
    whole, dot, frac = text.partition(".")
    if whole.lstrip("-").isdigit() and (not dot or frac.isdigit()):
        sign = -1 if whole.startswith("-") else 1
        ns = abs(int(whole)) * 10**9 + int((frac + "000000000")[:9] or 0)
        return sign * ns
    return int(round(float(text) * 1e9))


def _ns_to_seconds_text(ns: int) -> str:
    """Inverse of :func:`_seconds_text_to_ns`, 9 decimals."""
    sign = "-" if ns < 0 else ""
    seconds, rest = divmod(abs(ns), 10**9)
    return f"{sign}{seconds}.{rest:09d}"
