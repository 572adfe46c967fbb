"""Benchmark: SR training samples/s from a prepared store vs decoding the recording each time.

Both sides make the same samples (random 64 x 256 range crop wrapping in azimuth, masked
area 2x degradation, normalisation) from the same recording in the same run. The baseline
decodes the scan from the recording for every sample, as training straight from bags would;
the store side reads memory-mapped arrays, in-process and through a DataLoader with workers.

    python eval/bench/bench_data.py [RECORDING] [--samples N] [--workers 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CITY = ROOT / ".." / "shared" / "data" / "bags" / "os1-128-city-3scans.bag"
CROP = (64, 256)


def from_recording(path: Path, samples: int) -> float:
    """Samples/s decoding a frame from the recording for every sample."""
    import torch

    from lidarenh.data.crop import crop_wrapped, random_crop_origin
    from lidarenh.io.sources import open_recording
    from lidarenh.preprocess import ChannelNorm, degrade

    rec = open_recording(path)
    norm = ChannelNorm.for_channel("range")
    start = time.perf_counter()
    for i in range(samples):
        frame = rec[i % len(rec)]
        row0, col0 = random_crop_origin(frame.shape, CROP)
        hr = torch.from_numpy(crop_wrapped(frame.range, row0, col0, CROP))[None]
        mask = hr > 0
        lr, lr_mask = degrade(hr, mask, 2, "area")
        norm(lr, lr_mask), norm(hr, mask)
    return samples / (time.perf_counter() - start)


def from_store(store: Path, samples: int, workers: int) -> float:
    """Samples/s of SRPairs over the store, batches of 8 through a DataLoader."""
    from torch.utils.data import DataLoader

    from lidarenh.data.datasets import SRPairs
    from lidarenh.data.store import PreparedStore

    s = PreparedStore(store)
    scans = [(0, ref) for ref in s.scans()]
    dataset = SRPairs([s], scans, "range", 2, "area", crop=CROP, repeats=samples // len(scans))
    loader = DataLoader(dataset, batch_size=8, num_workers=workers, shuffle=True)
    start = time.perf_counter()
    count = sum(len(batch["hr"]) for batch in loader)  # includes worker start-up
    return count / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", nargs="?", type=Path, default=CITY)
    parser.add_argument("--samples", type=int, default=480)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    from lidarenh.data.store import prepare_store

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        store = prepare_store([args.recording], Path(tmp) / "store", progress=False)
        prepare_s = time.perf_counter() - start
        baseline = from_recording(args.recording, max(24, args.samples // 10))
        inline = from_store(store, args.samples, 0)
        workers = from_store(store, args.samples, args.workers)
    print(f"recording: {args.recording.name}  crop {CROP[0]}x{CROP[1]}  area x2  range")
    print(f"prepare store (once)                 : {prepare_s:8.2f} s")
    print(f"decode recording per sample          : {baseline:8.1f} samples/s")
    print(f"store, DataLoader 0 workers          : {inline:8.1f} samples/s  "
          f"ratio {inline / baseline:.1f}")
    print(f"store, DataLoader {args.workers} workers          : {workers:8.1f} samples/s  "
          f"ratio {workers / baseline:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
