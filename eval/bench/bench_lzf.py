"""Benchmark: vectorised LZF decoding (lidarenh.io.clouds.lzf) against the sequential decoder.

Decodes the point data of real PCD scans (compressed here with lzf_compress, as PCL's
binary_compressed stores them: field by field) with both decoders in the same run and prints
MB/s and the ratio. Run: ``python eval/bench/bench_lzf.py [--repeat 3] [CLOUD.pcd ...]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lidarenh.io.clouds.files import read_cloud
from lidarenh.io.clouds.lzf import lzf_compress, lzf_decompress_reference
from lidarenh.io.clouds.lzf import lzf_decompress_vectorised as vectorised

DEFAULT = [
    Path(__file__).resolve().parents[2] / "../shared/data/spinning" / name
    for name in ("kitti-raw-intensity/clouds/0000000000.pcd", "nuscenes/clouds/0.pcd",
                 "hilti/clouds/0.pcd")
]


def best_seconds(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("clouds", nargs="*", type=Path, default=DEFAULT)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    print(f"{'cloud':<36} {'MB':>5} {'ratio':>5} {'vector MB/s':>11} {'loop MB/s':>9} "
          f"{'speed-up':>8}")
    for path in args.clouds:
        points = read_cloud(path)
        raw = b"".join(np.ascontiguousarray(points[n]).tobytes() for n in points.dtype.names)
        packed = lzf_compress(raw)
        size = len(raw)
        assert vectorised(packed, size) == raw == lzf_decompress_reference(packed, size)
        vec = best_seconds(lambda p=packed, s=size: vectorised(p, s), args.repeat)
        loop = best_seconds(lambda p=packed, s=size: lzf_decompress_reference(p, s), args.repeat)
        mb = size / 1e6
        name = f"{path.parent.parent.name}/{path.name}"
        print(f"{name:<36} {mb:5.2f} {len(packed) / size:5.2f} {mb / vec:11.1f} "
              f"{mb / loop:9.1f} {loop / vec:7.2f}x")


if __name__ == "__main__":
    main()
