"""Super-resolved range scans out as point clouds: PCD files, .npz arrays or a ROS2 bag.

A super-resolved (sy H) x (sx W) range image becomes points along the rays of
:func:`lidarenh.sensor.upsampled.upsampled_geometry` (new rows at interpolated beam
elevations, new columns at interpolated azimuths, the sensor's beam-origin offset honoured).
The other channels, which the range model does not upsample, are repeated from the native pixel
under each new one (nearest) so the clouds keep their usual fields.

* ``pcd``: ``OUT/<stem>_<channel>_<tag>_pcd/<stamp seconds>.pcd``, one binary PCD per scan of
  the valid points, fields ``x y z`` (f32, m, sensor frame), ``range`` (f32, m), ``ring``
  (u16, upsampled row), ``t`` (u32, ns from scan start) and ``intensity`` / ``reflectivity``
  / ``ambient`` (f32) where the recording has signal / reflectivity / near-IR; plus
  ``poses.tum`` when the input has ground truth. The folder opens with ``open_recording``.
* ``npz``: ``OUT/<stem>_<scan:05d>_<channel>_<tag>.npz`` with organized ``xyz`` (sH, sW, 3)
  f32 (0 = no return), ``range`` (sH, sW) f32 m, ``valid`` bool, ``stamp_ns``, ``pose`` (4x4,
  NaN without ground truth) and ``geometry`` (the upsampled SensorGeometry as JSON text).
* ``bag``: ``OUT/<stem>_<channel>_<tag>_bag/``: a ROS2 bag in the ouster-ros layout
  (lidarenh.io.bags.write.BagWriter): organized destaggered ``/ouster/points``,
  ``/ouster/metadata`` describing the upsampled sensor, the image topics, and the input's ground
  truth, every pose at its own stamp, on ``/vrpn_client_node/lidarenh_sim/pose``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lidarenh.io.bags.write import BagWriter
from lidarenh.io.clouds.pcd import write_pcd
from lidarenh.io.frame import LidarFrame
from lidarenh.io.trajectory import Trajectory, write_tum
from lidarenh.sensor.geometry import SensorGeometry

CLOUD_FORMATS = ("pcd", "npz", "bag")
# channel -> PCD field name the cloud readers map back to it (to_frame.CHANNEL_FIELDS)
PCD_FIELDS = {"signal": "intensity", "reflectivity": "reflectivity", "near_ir": "ambient"}


def repeat_native(image: np.ndarray, factors: tuple[int, int]) -> np.ndarray:
    """(H, W, ...) -> (sy H, sx W, ...): every native pixel repeated over its new pixels."""
    sy, sx = factors
    return np.repeat(np.repeat(image, sy, axis=0), sx, axis=1)


def scan_points(frame: LidarFrame, sr_range: np.ndarray, geometry: SensorGeometry,
                factors: tuple[int, int]) -> dict[str, np.ndarray]:
    """Organized (sH, sW) arrays of one super-resolved scan.

    Returns ``range`` f32 m, ``valid`` bool, ``xyz`` (sH, sW, 3) f32 (0 = no return),
    ``t_ns`` u32 (the native pixel's time from scan start), and each channel the frame has
    (f32 sensor units, repeated from the native pixel).
    """
    rng = np.asarray(sr_range, dtype=np.float32)
    out = {"range": rng, "valid": rng > 0, "xyz": geometry.xyz(rng)}
    times = frame.pixel_times() - float(frame.timestamps.min())
    out["t_ns"] = repeat_native(np.rint(times * 1e9).clip(0, 2**32 - 1), factors).astype(np.uint32)
    for name in frame.channels_present():
        if name != "range":
            out[name] = repeat_native(frame.channel(name), factors).astype(np.float32)
    return out


def write_pcd_scan(folder: Path, frame: LidarFrame, scan: dict) -> Path:
    """One binary PCD of the valid points, named by the scan stamp in seconds."""
    valid = scan["valid"]
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("range", "<f4"), ("ring", "<u2"),
              ("t", "<u4")]
    fields += [(PCD_FIELDS[c], "<f4") for c in PCD_FIELDS if c in scan]
    cloud = np.zeros(int(valid.sum()), dtype=fields)
    xyz = scan["xyz"][valid]
    cloud["x"], cloud["y"], cloud["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    cloud["range"] = scan["range"][valid]
    cloud["ring"] = np.nonzero(valid)[0]
    cloud["t"] = scan["t_ns"][valid]
    for channel, name in PCD_FIELDS.items():
        if channel in scan:
            cloud[name] = scan[channel][valid]
    path = folder / f"{frame.stamp_ns // 10**9}.{frame.stamp_ns % 10**9:09d}.pcd"
    return write_pcd(path, cloud)


def write_npz_scan(path: Path, frame: LidarFrame, scan: dict, geometry: SensorGeometry,
                   pose: np.ndarray | None) -> Path:
    """``path`` (.npz) with the organized arrays of one scan (module docstring)."""
    np.savez(path, xyz=scan["xyz"], range=scan["range"], valid=scan["valid"],
             stamp_ns=np.int64(frame.stamp_ns),
             pose=np.full((4, 4), np.nan) if pose is None else np.asarray(pose, np.float64),
             geometry=json.dumps(geometry.to_dict()))
    return path


def write_truth_tum(folder: Path, truth: Trajectory | None) -> None:
    """``folder/poses.tum`` with every pose of the input's ground truth (nothing without)."""
    if truth is not None and len(truth):
        write_tum(truth, folder / "poses.tum")


class UpsampledBagWriter(BagWriter):
    """BagWriter (ouster-ros layout) of upsampled scans that copies the input's ground truth.

    Scans are written without a pose of their own; :meth:`write_truth` writes every pose of
    the input's trajectory at its own stamp instead (nothing is invented for inputs without).
    """

    def __init__(self, path: Path, geometry: SensorGeometry) -> None:
        super().__init__(path, "ouster-ros", geometry)

    def _write(self, key: str, stamp_ns: int, msg) -> None:
        if key == "pose" and not getattr(self, "_writing_truth", False):
            return  # the scan's own pose: the input's ground truth is copied instead
        super()._write(key, stamp_ns, msg)

    def write_frame(self, frame: LidarFrame, scan: dict) -> None:
        """One upsampled scan (arrays of :func:`scan_points`)."""
        shape = scan["range"].shape
        zeros = np.zeros(shape, np.float32)
        self.write_scan(frame.stamp_ns, {
            "range_mm": np.rint(scan["range"].astype(np.float64) * 1000).astype(np.uint32),
            "xyz": scan["xyz"],
            "signal": scan.get("signal", zeros),
            "reflectivity": np.clip(scan.get("reflectivity", zeros), 0, 65535).astype(np.uint16),
            "near_ir": np.clip(scan.get("near_ir", zeros), 0, 65535).astype(np.uint16),
            "t_ns": scan["t_ns"],
        }, np.eye(4))

    def write_truth(self, truth: Trajectory | None) -> None:
        """Every pose of the input's ground truth, at its own stamp."""
        if truth is None:
            return
        self._writing_truth = True
        try:
            for stamp, pose in zip(truth.stamps_ns, truth.poses, strict=True):
                self._write("pose", int(stamp), self._pose(int(stamp), pose))
        finally:
            self._writing_truth = False
