"""Benchmark and check: lidarenh's cloud and trajectory readers against the libraries.

For each format, both readers read the same files in the same run; the values must be the same
bits (fields, dtypes, order) and the time ratio is library / lidarenh (below 1: the library is
faster). The files:

- PCD ``binary``: every scan of ../shared/data (BALM, nuScenes, Hilti, KITTI raw: 161 files);
  ``binary_compressed`` (liblzf) and ``ascii``: every `--every`-th of them, written by pypcd4;
- PLY ascii, binary little- and big-endian: the same scans written by plyfile;
- trajectories: BALM's poses.tum, the Ouster KITTI pose file, the nuScenes and Hilti pose
  folders, and a 4541-pose TUM / KITTI file (a KITTI sequence's length) made from BALM's.

The library readers are called as a user of each library would (pypcd4 ``PointCloud.from_path``
then ``pc_data``; plyfile ``PlyData.read`` then the vertex data in native byte order; evo
``file_interface.read_tum_trajectory_file`` / ``read_kitti_poses_file``).

    python eval/bench/bench_readers.py [--repeat 3] [--every 8] [--only pcd,ply,trajectory]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
SCANS = ("real/balm-os0-64-70scans/clouds", "spinning/hilti/clouds",
         "spinning/kitti-raw-intensity/clouds", "spinning/nuscenes/clouds")


def best_seconds(fn, repeat: int) -> float:
    """The least CPU time of `repeat` runs (on a shared machine, wall time counts the other
    processes' turns; every reader here runs on one thread)."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return min(times)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Same dtype (names, types, byte order) and the same bytes."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def compare(label: str, files: list, ours, theirs, repeat: int) -> None:
    """Print how many files differ and the time of each reader over all `files`."""
    differ = [f for f in files if not same_bits(ours(f), theirs(f))]
    mine = best_seconds(lambda: [ours(f) for f in files], repeat)
    lib = best_seconds(lambda: [theirs(f) for f in files], repeat)
    print(f"{label:<30} {len(files):>5} {len(differ):>6} {mine * 1e3:>11.1f} {lib * 1e3:>10.1f} "
          f"{lib / mine:>7.2f}" + (f"  first differing: {differ[0]}" if differ else ""))


def bench_pcd(scans: list[Path], every: int, repeat: int, tmp: Path) -> None:
    from pypcd4 import Encoding, PointCloud

    from lidarenh.io.clouds.pcd import read_pcd

    def theirs(path):
        return PointCloud.from_path(path).pc_data

    compare("PCD binary (shared scans)", scans, read_pcd, theirs, repeat)
    for encoding in (Encoding.BINARY_COMPRESSED, Encoding.ASCII):
        written = []
        for i, scan in enumerate(scans[::every]):
            written.append(tmp / f"{i}_{encoding.value}.pcd")
            PointCloud.from_path(scan).save(written[-1], encoding=encoding)
        compare(f"PCD {encoding.value} (pypcd4)", written, read_pcd, theirs, repeat)


def bench_ply(scans: list[Path], every: int, repeat: int, tmp: Path) -> None:
    from plyfile import PlyData, PlyElement
    from pypcd4 import PointCloud

    from lidarenh.io.clouds.ply import read_ply

    def theirs(path):
        data = PlyData.read(path)["vertex"].data
        return data.astype(data.dtype.newbyteorder("="))

    for fmt, order in (("ascii", "="), ("binary_little_endian", "<"), ("binary_big_endian", ">")):
        written = []
        for i, scan in enumerate(scans[::every]):
            vertex = PlyElement.describe(PointCloud.from_path(scan).pc_data, "vertex")
            written.append(tmp / f"{i}_{fmt}.ply")
            PlyData([vertex], text=fmt == "ascii", byte_order=order).write(written[-1])
        compare(f"PLY {fmt} (plyfile)", written, read_ply, theirs, repeat)


def bench_trajectories(repeat: int, tmp: Path) -> None:
    from evo.tools import file_interface

    from lidarenh.io.trajectory import Trajectory, read_trajectory, write_kitti, write_tum

    tum = DATA / "real/balm-os0-64-70scans/poses.tum"
    base = read_trajectory(tum)
    count = 4541
    reps = -(-count // len(base))
    poses = np.concatenate([base.poses] * reps)[:count].copy()
    poses[:, 0, 3] += np.repeat(np.arange(reps), len(base))[:count] * 11.3
    stamps = base.stamps_ns[0] + np.arange(count) * 100_000_123  # ns a float64 second rounds
    long = Trajectory(stamps, poses)
    long_tum, long_kitti = write_tum(long, tmp / "long.tum"), write_kitti(long, tmp / "long.txt")

    def evo_tum(path):
        traj = file_interface.read_tum_trajectory_file(path)
        return np.round(traj.timestamps * 1e9).astype(np.int64), np.array(traj.poses_se3)

    def evo_kitti(path):
        return np.array(file_interface.read_kitti_poses_file(path).poses_se3)

    for label, path in (("TUM BALM poses.tum", tum), ("TUM 4541 poses", long_tum)):
        ours, (evo_ns, evo_poses) = read_trajectory(path, "tum"), evo_tum(path)
        print(f"{label:<30} stamps: max {np.abs(ours.stamps_ns - evo_ns).max()} ns apart "
              f"(lidarenh exact: {path != long_tum or np.array_equal(ours.stamps_ns, stamps)}), "
              f"poses max {np.abs(ours.poses - evo_poses).max():.1e} apart")
        compare(label + " (poses)", [path], lambda p: read_trajectory(p, "tum").poses,
                lambda p: evo_tum(p)[1], repeat)
    kitti = DATA / "ouster/OS-1-128_v2.3.0_1024x10_lb_n3_poses_kitti.txt"
    for label, path in (("KITTI Ouster poses", kitti), ("KITTI 4541 poses", long_kitti)):
        compare(label, [path], lambda p: read_trajectory(p, "kitti").poses, evo_kitti, repeat)
    for name in ("nuscenes", "hilti"):
        files = sorted((DATA / "spinning" / name / "poses").glob("*.txt"),
                       key=lambda p: int(p.stem))
        try:
            compare(f"pose folder {name}", files,
                    lambda p: read_trajectory(p, "kitti").poses, evo_kitti, repeat)
        except Exception as exc:  # noqa: BLE001 - the library's refusal is the finding
            print(f"pose folder {name:<18} evo refuses {files[0].name}: {exc}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--every", type=int, default=8, help="PCD/PLY rewrites of every n-th scan")
    parser.add_argument("--only", default="pcd,ply,trajectory")
    args = parser.parse_args(argv)
    scans = [f for folder in SCANS for f in sorted((DATA / folder).glob("*.pcd"))]
    if not scans:
        raise SystemExit(f"no scans under {DATA}: the benchmark reads ../shared/data")
    print(f"{'format':<30} {'files':>5} {'differ':>6} {'lidarenh ms':>11} {'library ms':>10} "
          f"{'lib/ours':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        if "pcd" in args.only:
            bench_pcd(scans, args.every, args.repeat, Path(tmp))
        if "ply" in args.only:
            bench_ply(scans, args.every, args.repeat, Path(tmp))
        if "trajectory" in args.only:
            bench_trajectories(args.repeat, Path(tmp))


if __name__ == "__main__":
    main()
