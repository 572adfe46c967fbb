"""A tiny ray-cast scene (a room with pillars) for odometry tests that need exact geometry."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.io.frame import LidarFrame
from lidarenh.sensor.geometry import SensorGeometry

ROOM = (np.array([-12.0, -7.0, -1.5]), np.array([12.0, 7.0, 3.5]))
PILLARS = [
    (np.array([x - 0.4, y - 0.4, -1.5]), np.array([x + 0.4, y + 0.4, 3.5]))
    for x, y in ((3.0, 2.5), (-4.0, -3.0), (6.0, -4.0), (-7.0, 4.0))
]


def _hit_box(o, d, lo, hi, inside):
    """Distance along unit rays (N, 3) to an axis-aligned box; inf where missed."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    near, far = np.nanmax(np.minimum(t1, t2), axis=1), np.nanmin(np.maximum(t1, t2), axis=1)
    t = far if inside else np.where((near <= far) & (near > 0), near, np.inf)
    return np.where(t > 0, t, np.inf)


def render(geometry: SensorGeometry, pose: np.ndarray, index: int = 0) -> LidarFrame:
    """Frame of the room seen by a sensor at `pose` (world <- sensor), no motion in the scan."""
    n = geometry.beam_origin_m
    o = (geometry.ray_origins().reshape(-1, 3) @ pose[:3, :3].T) + pose[:3, 3]
    d = geometry.ray_directions().reshape(-1, 3) @ pose[:3, :3].T
    t = _hit_box(o, d, *ROOM, inside=True)
    for lo, hi in PILLARS:
        t = np.minimum(t, _hit_box(o, d, lo, hi, inside=False))
    rng = np.where(np.isfinite(t), t + n, 0.0).reshape(geometry.H, geometry.W).astype(np.float32)
    idx = np.where(rng > 0, np.arange(rng.size).reshape(rng.shape), -1).astype(np.int64)
    return LidarFrame(
        range=rng,
        xyz=geometry.xyz(rng),
        point_index=idx,
        timestamps=np.arange(geometry.W) / geometry.W / geometry.frequency_hz,
        stamp_ns=index * 100_000_000,
        geometry=geometry,
        index=index,
    ).validate()


@pytest.fixture
def room():
    """render(pose) for an OS0-64 at 512 columns (a fast stand-in for the simulator)."""
    geometry = SensorGeometry.from_model("os0-64", columns=512)
    return lambda pose, index=0: render(geometry, pose, index)
