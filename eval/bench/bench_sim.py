"""Benchmark: simulated OS0-128 1024-column scans per second, bag writing included.

For each scene, in one run:
* ``sequence``: `simulate_sequence` end to end (ray casting, physics, ROS2 bag writing);
* ``cast, culled``: the ray casting of one sweep as the simulator does it;
* ``cast, brute``: the same sweep with every primitive tested against every ray (the baseline
  the view-cone culling is measured against; the hits are identical, see the tests).
The target is 200 scans in under 2 minutes on 2 cores, i.e. >= 1.67 scans/s. ``scans/s`` is
wall clock (what a user waits); ``per CPU s`` divides by the CPU time of the process and its
workers, i.e. scans per second of one unloaded core when other jobs share the machine.

    nice python eval/bench/bench_sim.py [--scans 20] [--scenes hall road forest] \
        [--layout ouster-ros]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from lidarenh.sim import build_scene, simulate_sequence
from lidarenh.sim.primitives.raycast import ScanView, cast_rays
from lidarenh.sim.scan import ScanSimulator
from lidarenh.sim.sequence import sim_geometry

TARGET_SCANS_PER_S = 200 / 120.0


def cast_times(scene: str, repeat: int = 3) -> tuple[float, float]:
    """Seconds per sweep of culled and brute-force ray casting."""
    sim = ScanSimulator(
        build_scene(scene, seed=0, duration_s=10.0), sim_geometry("os0-128", 1024, 10.0)
    )
    origins, directions, poses = sim.rays(1.0)
    view = sim._view(poses)
    everything = ScanView(
        view.origin, view.rotation, view.column_azimuth, view.row_altitude, 1e9, np.pi, 1e9
    )
    out = []
    for v in (view, everything):
        t0 = time.perf_counter()
        for _ in range(repeat):
            cast_rays(sim.scene.primitives, origins, directions, v)
        out.append((time.perf_counter() - t0) / repeat)
    return out[0], out[1]


def _cpu_seconds() -> float:
    """CPU time of this process and of its finished children (the simulation workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scans", type=int, default=20)
    parser.add_argument("--scenes", nargs="+", default=["hall", "road", "forest"])
    parser.add_argument("--layout", default="ouster-ros", choices=("ouster-ros", "tiers"))
    parser.add_argument("--workers", type=int, default=None, help="simulation processes")
    args = parser.parse_args(argv)
    print(
        f"OS0-128 1024 x 10 Hz, {args.scans} scans, layout {args.layout}; "
        f"target >= {TARGET_SCANS_PER_S:.2f} scans/s (200 scans in 2 min)"
    )
    print(
        f"{'scene':9s} {'scans/s':>8s} {'per CPU s':>9s} {'200 scans':>10s} {'target':>7s} "
        f"{'cast ms':>8s} {'brute ms':>9s} {'speedup':>8s}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for scene in args.scenes:
            name = f"{scene}.bag" if args.layout == "tiers" else scene
            t0, c0 = time.perf_counter(), _cpu_seconds()
            simulate_sequence(
                scene, args.scans, out=Path(tmp) / name, layout=args.layout, workers=args.workers
            )
            rate = args.scans / (time.perf_counter() - t0)
            cpu_rate = args.scans / (_cpu_seconds() - c0)
            culled, brute = cast_times(scene)
            ok = "ok" if rate >= TARGET_SCANS_PER_S else "MISS"
            print(
                f"{scene:9s} {rate:8.2f} {cpu_rate:9.2f} {200 / rate:9.0f}s {ok:>7s} "
                f"{1e3 * culled:8.0f} {1e3 * brute:9.0f} {brute / culled:7.1f}x",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
