"""Benchmark: reading recordings into LidarFrames vs the plain read any user pays.

1. A bag: both sides read the same PointCloud2 messages in the same run; the baseline only
   deserializes them (what any rosbags user pays), the reader also builds the destaggered
   images, xyz, point_index and timestamps.
2. The BALM folder of 70 unorganized PCDs: the baseline parses each header and reads the
   binary body with numpy into (N, 3) xyz and (N,) intensity; the reader also finds every
   point's ring (levelled elevation rings), projects it and builds the images. The folder is
   opened (rings fitted) once, outside the timing, as a training loop would. The projection
   must not cost more than 3x the plain read. A floor is printed beside it: the plain read
   and then only the frame's images written from pixels found beforehand (no ring, azimuth
   or tilt), what any reader of the frame contract pays at least.

The ratios say what the frames cost on top (time ratio: frames / plain).

    python eval/bench/bench_io.py [BAG] [--clouds FOLDER] [--repeat N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CITY = ROOT / ".." / "shared" / "data" / "bags" / "os1-128-city-3scans.bag"
BALM = ROOT / ".." / "shared" / "data" / "real" / "balm-os0-64-70scans"
PCD_TYPES = {"F": "f", "U": "u", "I": "i"}


def plain_rosbags(path: Path, topic: str) -> int:
    """Deserialize every message of `topic`; returns how many."""
    from rosbags.highlevel import AnyReader

    count = 0
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        for conn, _, raw in reader.messages(connections=conns):
            reader.deserialize(raw, conn.msgtype)
            count += 1
    return count


def lidarenh_frames(path: Path) -> int:
    """Open the bag and build every LidarFrame; returns how many."""
    from lidarenh.io.bags.read import open_bag

    with open_bag(path) as rec:
        return sum(1 for _ in rec)


def plain_pcd(path: Path):
    """A binary PCD read the plain numpy way: (N, 3) float32 xyz and (N,) intensity."""
    blob = path.read_bytes()
    end = blob.index(b"DATA binary\n") + len(b"DATA binary\n")
    header = dict(line.split(" ", 1) for line in blob[:end].decode().splitlines()
                  if line and not line.startswith("#"))
    fields, sizes, types = (header[k].split() for k in ("FIELDS", "SIZE", "TYPE"))
    dtype = np.dtype([(f, f"<{PCD_TYPES[t]}{s}") for f, s, t in zip(fields, sizes, types,
                                                                     strict=True)])
    points = np.frombuffer(blob, dtype=dtype, offset=end, count=int(header["POINTS"]))
    return np.stack([points["x"], points["y"], points["z"]], axis=-1), points["intensity"].copy()


def bench_cloud_folder(folder: Path, repeat: int) -> None:
    """Frames of a cloud folder against plain numpy PCD reads of the same files."""
    from lidarenh.io.clouds.folder import open_cloud_folder

    rec = open_cloud_folder(folder)
    files = rec.files
    g = rec.geometry
    print(f"clouds: {folder.name}  scans: {len(rec)}  image: {g.H}x{g.W}  rows: {g.rows_from}")
    pixels = [scan_pixels(f, g) for f in files]  # the floor's pixels, found outside its timing
    # wall time, and CPU time (on a shared machine a long loop is preempted more often)
    for clock, name in ((time.perf_counter, "wall"), (time.process_time, "cpu")):
        plain = best_rate(lambda: sum(1 for f in files if plain_pcd(f)[0].size), repeat, clock)
        frames = best_rate(lambda: sum(1 for _ in rec), repeat, clock)
        print(f"plain numpy PCD read (xyz, intensity), {name:4s} : {plain:8.1f} scans/s")
        print(f"lidarenh LidarFrames (folder open), {name:4s}    : {frames:8.1f} frames/s  "
              f"time ratio {plain / frames:.2f} (limit 3); the projection alone (frame minus "
              f"plain read) {plain / frames - 1:.2f}x the read")
        if any(px is None for px in pixels):
            print("  floor: not measured (some points are not returns)")
            continue
        floor = best_rate(lambda: sum(1 for f, px in zip(files, pixels, strict=True)
                                      if image_writes(f, px, g)[0].size), repeat, clock)
        print(f"  floor: the read + the frame's images written from known pixels, {name:4s}: "
              f"{floor:8.1f} scans/s  time ratio {plain / floor:.2f}")


def scan_pixels(path: Path, geometry) -> np.ndarray | None:
    """(N,) int32 padded pixel of each point of a PCD scan, as the reader finds them; None
    when some point is not a return (the floor's pixels would not line up with its points)."""
    from lidarenh.sensor import pixel_kernels
    from lidarenh.sensor.pixels import return_pixels

    returns = pixel_kernels.split_returns(
        *(np.ascontiguousarray(c) for c in plain_pcd(path)[0].T), np.empty(0))
    return None if returns[6].size else return_pixels(geometry, returns)


def image_writes(path: Path, pixels: np.ndarray, geometry):
    """The plain read, then only what no projection can skip: the frame's images (point index,
    range, xyz, signal) written from pixels known beforehand. A floor for any reader of the
    frame contract (DESIGN.md: int64 point_index, float32 xyz, range and signal images)."""
    from lidarenh.sensor import pixel_kernels

    xyz, intensity = plain_pcd(path)
    x, y, z = (np.ascontiguousarray(xyz[:, k]) for k in range(3))  # 1.3x faster writes
    ranges = np.sqrt(x * x + y * y + z * z)
    # the kernel takes entry N as the empty pixel's: the last point (1 of ~73 k) is left out
    return pixel_kernels.nearest_fill(pixels, np.empty(0, np.int64), ranges, x, y, z,
                                      intensity, geometry.W, geometry.H)


def best_rate(fn, repeat: int, clock=time.perf_counter) -> float:
    """Frames per second of the fastest of `repeat` runs (least disturbed by other jobs)."""
    best = float("inf")
    for _ in range(repeat):
        start = clock()
        frames = fn()
        best = min(best, clock() - start)
    return frames / best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", nargs="?", type=Path, default=CITY)
    parser.add_argument("--clouds", type=Path, default=BALM,
                        help="folder of unorganized clouds (default: the BALM sequence)")
    parser.add_argument("--repeat", type=int, default=5, help="runs per side; the best counts")
    args = parser.parse_args(argv)

    from lidarenh.io.bags.read import open_bag

    with open_bag(args.bag) as rec:  # also warms imports and the page cache
        topic, scans, shape = rec.topic, len(rec), (rec.geometry.H, rec.geometry.W)
        # frames only: the recording already open (geometry estimated once per bag)
        iterate = best_rate(lambda: sum(1 for _ in rec), args.repeat)
    baseline = best_rate(lambda: plain_rosbags(args.bag, topic), args.repeat)
    ours = best_rate(lambda: lidarenh_frames(args.bag), args.repeat)
    print(f"bag: {args.bag.name}  topic: {topic}  scans: {scans}  image: {shape[0]}x{shape[1]}")
    print(f"plain rosbags open + deserialize  : {baseline:8.1f} frames/s")
    print(f"lidarenh open_bag + LidarFrames   : {ours:8.1f} frames/s  "
          f"ratio {ours / baseline:.2f}")
    print(f"lidarenh LidarFrames (bag open)   : {iterate:8.1f} frames/s  "
          f"ratio {iterate / baseline:.2f}")
    bench_cloud_folder(args.clouds, args.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
