"""Benchmark: reading a bag into LidarFrames vs a plain rosbags deserialize loop.

Both sides read the same PointCloud2 messages of the same bag in the same run; the baseline
only deserializes them (what any rosbags user pays), the reader also builds the destaggered
images, xyz, point_index and timestamps. The ratio says what the frames cost on top.

    python eval/bench_io.py [BAG] [--repeat N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITY = ROOT / ".." / "shared" / "data" / "bags" / "os1-128-city-3scans.bag"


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


def best_rate(fn, repeat: int) -> float:
    """Frames per second of the fastest of `repeat` runs (least disturbed by other jobs)."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        frames = fn()
        best = min(best, time.perf_counter() - start)
    return frames / best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", nargs="?", type=Path, default=CITY)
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
