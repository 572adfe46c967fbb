"""The simulated scans of a sequence, in order, optionally computed by worker processes.

Every scan draws its noise from its own generator, seeded by (seed, scan index), so the scans
do not depend on the order or the process that computes them: one worker or several give the
same bytes. Workers are spawned (not forked: the caller may hold threads, e.g. torch's).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sim.geometry import sim_geometry
from lidarenh.sim.scan import ScanSimulator, SimScan
from lidarenh.sim.scenes import build_scene

# Fixed bag start time (2020-09-13 12:26:40 UTC): stamps never depend on the wall clock.
START_NS = 1_600_000_000 * 10**9
MIN_SCANS_PER_WORKER = 4  # below this, starting processes costs more than it saves


@dataclass(frozen=True)
class SequenceSpec:
    """Everything that determines a simulated sequence (picklable, for workers)."""

    scene: str
    scans: int
    sensor: str = "os0-128"
    seed: int = 0
    columns: int = 1024
    frequency_hz: float = 10.0
    near_field_m: float = 0.0

    @property
    def period_ns(self) -> int:
        return int(round(1e9 / self.frequency_hz))

    def geometry(self) -> SensorGeometry:
        return sim_geometry(self.sensor, self.columns, self.frequency_hz)

    def simulator(self) -> ScanSimulator:
        duration = self.scans * self.period_ns * 1e-9 + 1.0
        world = build_scene(self.scene, seed=self.seed, duration_s=duration)
        return ScanSimulator(world, self.geometry(), self.near_field_m)

    def scan(self, simulator: ScanSimulator, index: int) -> SimScan:
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 1, index]))
        return simulator.scan(index * self.period_ns * 1e-9, rng)


_WORKER: dict = {}


def _init_worker(spec: SequenceSpec) -> None:
    _WORKER["spec"], _WORKER["sim"] = spec, spec.simulator()


def _worker_scan(index: int) -> SimScan:
    return _WORKER["spec"].scan(_WORKER["sim"], index)


def default_workers() -> int:
    """Two worker processes where there are two cores or more (the simulator's budget)."""
    return max(1, min(2, os.cpu_count() or 1))


def simulate_scans(
    scene: str,
    scans: int,
    *,
    sensor: str = "os0-128",
    seed: int = 0,
    columns: int = 1024,
    frequency_hz: float = 10.0,
    workers: int | None = None,
    near_field_m: float = 0.0,
) -> Iterator[tuple[int, SimScan, SensorGeometry]]:
    """The scans :func:`lidarenh.sim.simulate_sequence` writes, without writing them.

    Args:
        workers: processes computing scans (None: :func:`default_workers`; 1: in this one).
        near_field_m: the signal's near field (:func:`lidarenh.sim.channels.render_channels`).

    Yields:
        (stamp_ns, scan, geometry) per scan, in order; stamps start at :data:`START_NS`.
    """
    spec = SequenceSpec(scene, scans, sensor, seed, columns, frequency_hz, near_field_m)
    geometry = spec.geometry()
    workers = default_workers() if workers is None else max(1, int(workers))
    if workers == 1 or scans < MIN_SCANS_PER_WORKER * workers:
        simulator = spec.simulator()
        for i in range(scans):
            yield START_NS + i * spec.period_ns, spec.scan(simulator, i), geometry
        return
    context = multiprocessing.get_context("spawn")
    with context.Pool(workers, initializer=_init_worker, initargs=(spec,)) as pool:
        for i, scan in enumerate(pool.imap(_worker_scan, range(scans))):
            yield START_NS + i * spec.period_ns, scan, geometry
