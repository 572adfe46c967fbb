"""Synthetic recordings (real SensorGeometry, realistic range images) for store/datamodule tests."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from lidarenh.io.frame import LidarFrame
from lidarenh.sensor.geometry import SensorGeometry


class SyntheticRecording:
    """A Recording of `n` scans of a room-like scene seen by a nominal Ouster model.

    Range varies smoothly with azimuth and beam (walls 3-12 m) with ~10 % of pixels missing;
    signal/near-IR/reflectivity are positive and heavy-tailed. `path` is a small real file, so
    the store can fingerprint it. `fail_at` raises in scan `fail_at`; `delay_s` slows reading;
    scans in `empty_at` have no return at all.
    """

    def __init__(
        self,
        path: Path,
        n: int = 4,
        model: str = "os1-32",
        columns: int = 512,
        channels: tuple[str, ...] = ("signal", "near_ir", "reflectivity"),
        seed: int = 0,
        fail_at: int | None = None,
        delay_s: float = 0.0,
        empty_at: tuple[int, ...] = (),
    ) -> None:
        self.path = Path(path)
        if not self.path.exists():
            self.path.write_text(f"synthetic recording seed={seed} n={n} model={model}\n")
        self.geometry = SensorGeometry.from_model(model, columns=columns)
        self.ground_truth = None
        self.n, self.channels, self.seed = n, channels, seed
        self.fail_at, self.delay_s, self.empty_at = fail_at, delay_s, empty_at

    def __len__(self) -> int:
        return self.n

    def __iter__(self):
        return (self[i] for i in range(self.n))

    def describe(self) -> dict:
        return {"format": "synthetic"}

    def __getitem__(self, index: int) -> LidarFrame:
        if index == self.fail_at:
            raise RuntimeError(f"injected failure at scan {index}")
        time.sleep(self.delay_s)
        g = self.geometry
        rng = np.random.default_rng(self.seed * 1000 + index)
        az = np.linspace(0, 2 * np.pi, g.W, endpoint=False)[None, :]
        rows = np.arange(g.H)[:, None]
        rng_m = 7.0 + 4.0 * np.sin(3 * az + 0.1 * index) + 0.05 * rows
        rng_m = np.where(rng.random((g.H, g.W)) < 0.1, 0.0, rng_m).astype(np.float32)
        if index in self.empty_at:
            rng_m[:] = 0.0
        extra = {
            c: (rng.gamma(2.0, 200.0, (g.H, g.W)) + 1).astype(np.float32) for c in self.channels
        }
        valid = rng_m > 0
        return LidarFrame(
            range=rng_m,
            xyz=g.xyz(rng_m),
            point_index=np.where(valid, np.arange(g.H * g.W).reshape(g.H, g.W), -1),
            timestamps=np.arange(g.W, dtype=np.float64) / g.W / g.frequency_hz,
            stamp_ns=10**9 + index * 10**8,
            geometry=g,
            source=str(self.path),
            index=index,
            **extra,
        )


@pytest.fixture
def synthetic(tmp_path):
    """Factory: synthetic('name.bag', n=4, ...) -> SyntheticRecording under tmp_path."""

    def make(name: str = "synthetic.bag", **kwargs) -> SyntheticRecording:
        return SyntheticRecording(tmp_path / name, **kwargs)

    return make
