"""One simulated sweep: rolling-shutter rays from the sensor geometry, cast, then sensed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sim.channels import max_range_for, render_channels, sun_shadow
from lidarenh.sim.primitives.raycast import Hits, ScanView, cast_rays
from lidarenh.sim.scene import Scene


@dataclass
class SimScan:
    """A simulated scan, destaggered (H, W), in the units the driver writes.

    Attributes:
        range_mm: uint32 millimetres, 0 = no return.
        range: float32 metres (range_mm / 1000), 0 = no return.
        xyz: float32 (H, W, 3) sensor frame, metres: ``geometry.xyz(range)``, 0 where no return.
        signal: float32 photons; reflectivity: uint16 0-255; near_ir: uint16 counts.
        column_time_ns: (W,) uint32 time of each measurement column from scan start.
        t_ns: (H, W) uint32 time of each pixel (its measurement column's).
        pose: (4, 4) world <- sensor at scan start (ground truth).
    """

    range_mm: np.ndarray
    range: np.ndarray
    xyz: np.ndarray
    signal: np.ndarray
    reflectivity: np.ndarray
    near_ir: np.ndarray
    column_time_ns: np.ndarray
    t_ns: np.ndarray
    pose: np.ndarray

    def as_fields(self) -> dict:
        """The arrays :meth:`lidarenh.io.bags.write.BagWriter.write_scan` takes."""
        return {
            "range_mm": self.range_mm,
            "xyz": self.xyz,
            "signal": self.signal,
            "reflectivity": self.reflectivity,
            "near_ir": self.near_ir,
            "t_ns": self.t_ns,
        }


class ScanSimulator:
    """Simulates sweeps of `geometry` moving through `scene`; caches the sensor-frame rays."""

    def __init__(self, scene: Scene, geometry: SensorGeometry, near_field_m: float = 0.0) -> None:
        self.scene, self.geometry, self.near_field_m = scene, geometry, float(near_field_m)
        self.origins = geometry.ray_origins()  # (H, W, 3) sensor frame
        self.directions = geometry.ray_directions()
        self.mcol = geometry.measurement_columns()
        # staggered (measurement column, xyz, row) copies: one batched matmul per sweep
        self._origins_st = np.ascontiguousarray(geometry.stagger(self.origins).transpose(1, 2, 0))
        self._directions_st = np.ascontiguousarray(
            geometry.stagger(self.directions).transpose(1, 2, 0)
        )
        self._rows = np.arange(geometry.H)[:, None]
        self.max_range = max_range_for(geometry.model)
        mid = geometry.H // 2
        self.column_azimuth = np.arctan2(self.directions[mid, :, 1], self.directions[mid, :, 0])
        self.row_altitude = np.arcsin(np.clip(self.directions[:, 0, 2], -1, 1))
        # destaggered rows are aligned to within half a column; allow three
        self.slack = 3 * 2 * np.pi / geometry.W
        w = geometry.W
        self.column_time_ns = np.round(np.arange(w) * 1e9 / (w * geometry.frequency_hz))
        self.column_time_ns = self.column_time_ns.astype(np.uint32)

    def rays(self, start_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World rays of the sweep starting at `start_s`, each from its own column's pose.

        Returns:
            origins (H, W, 3), directions (H, W, 3) world, and the column poses (W, 4, 4).
        """
        poses = self.scene.poses(start_s + self.column_time_ns * 1e-9)  # (W, 4, 4)
        rot, trans = poses[:, :3, :3], poses[:, :3, 3:]  # (W, 3, 3), (W, 3, 1)
        origins = (rot @ self._origins_st + trans).transpose(2, 0, 1)  # (H, W, 3) staggered
        directions = (rot @ self._directions_st).transpose(2, 0, 1)
        return origins[self._rows, self.mcol], directions[self._rows, self.mcol], poses

    def hits(self, start_s: float) -> tuple[Hits, np.ndarray, np.ndarray]:
        """Noise-free ray hits of the sweep: (hits, world directions, column poses)."""
        origins, directions, poses = self.rays(start_s)
        view = self._view(poses)
        return cast_rays(self.scene.primitives, origins, directions, view), directions, poses

    def scan(self, start_s: float, rng: np.random.Generator) -> SimScan:
        """Simulate the sweep that starts at `start_s` seconds into the sequence."""
        g = self.geometry
        hits, directions, poses = self.hits(start_s)
        lighting = self.scene.lamps_near(poses[len(poses) // 2, :3, 3], self.max_range)
        shade = sun_shadow(self.scene.primitives, hits, lighting)  # None indoors
        ch = render_channels(hits, directions, g.beam_origin_m, self.max_range, lighting, rng,
                             shade, self.near_field_m)
        range_m = ch.range_mm.astype(np.float64) / 1000.0
        return SimScan(
            range_mm=ch.range_mm,
            range=range_m.astype(np.float32),
            xyz=g.xyz(range_m),
            signal=ch.signal,
            reflectivity=ch.reflectivity,
            near_ir=ch.near_ir,
            column_time_ns=self.column_time_ns,
            t_ns=self.column_time_ns[self.mcol],
            pose=poses[0],
        )

    def _view(self, poses: np.ndarray) -> ScanView:
        """Culling cone of the sweep: mid-scan pose widened by the motion during the sweep."""
        mid = poses[len(poses) // 2]
        travel = np.linalg.norm(poses[:, :3, 3] - mid[:3, 3], axis=1).max()
        rel = np.einsum("ji,wjk->wik", mid[:3, :3], poses[:, :3, :3])  # mid^T @ R_w
        cos_angle = np.clip((np.trace(rel, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
        turn = float(np.arccos(cos_angle).max())
        return ScanView(
            mid[:3, 3],
            mid[:3, :3],
            self.column_azimuth,
            self.row_altitude,
            float(travel),
            turn + self.slack,
            self.max_range + 1.0,
        )
