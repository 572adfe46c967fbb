"""`LidarFrame`: one destaggered scan, its channels, its points and where each pixel came from."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.geometry import SensorGeometry

CHANNELS = ("range", "signal", "near_ir", "reflectivity")


@dataclass
class LidarFrame:
    """One scan as pixel-aligned, destaggered H x W images.

    Attributes:
        range: (H, W) float32, metres; 0 = no return.
        xyz: (H, W, 3) float32, metres, sensor frame; 0 where there is no return.
        point_index: (H, W) int64, index into the source cloud of the point each pixel came
            from; -1 where none. Consumers map pixels to points through this, never by
            recomputing a stagger.
        timestamps: (W,) float64, seconds from scan start, per MEASUREMENT column m (the
            firing order of the sensor); destaggered pixel (r, c) was measured at column
            ``m = (c - shift[r]) % W``, see :meth:`pixel_times`.
        stamp_ns: scan time, integer nanoseconds (the message/header or packet time).
        geometry: the sensor that made the scan.
        signal, near_ir, reflectivity: (H, W) float32 in sensor units, or None when the
            recording lacks that channel (never a zero-filled image).
        source: path of the recording the frame was read from.
        index: scan number within that recording (0-based).
        points: the source cloud as a structured array (N,) with its original fields, when the
            reader keeps it (needed to write sampled clouds in the input's layout); else None.
        second_index: (H, W) int64, the second-return layer of an unorganized cloud's image:
            the index of the nearest of the other points that fell into the pixel, -1 where
            none; None for organized clouds (one point a pixel). The images show the first
            layer; :meth:`indices_under` and :meth:`pixel_of` take both.
    """

    range: np.ndarray
    xyz: np.ndarray
    point_index: np.ndarray
    timestamps: np.ndarray
    stamp_ns: int
    geometry: SensorGeometry
    signal: np.ndarray | None = None
    near_ir: np.ndarray | None = None
    reflectivity: np.ndarray | None = None
    source: str = ""
    index: int = 0
    points: np.ndarray | None = field(default=None, repr=False)
    second_index: np.ndarray | None = field(default=None, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the images."""
        return self.range.shape  # type: ignore[return-value]

    @property
    def valid(self) -> np.ndarray:
        """(H, W) bool, True where the pixel has a return."""
        return self.range > 0

    def pixel_times(self) -> np.ndarray:
        """(H, W) float64 seconds from scan start at which each destaggered pixel was measured."""
        return self.timestamps[self.geometry.measurement_columns()]

    def layers(self) -> list[np.ndarray]:
        """The (H, W) point-index layers: ``point_index``, then ``second_index`` if any."""
        return [self.point_index] + ([] if self.second_index is None else [self.second_index])

    def indices_under(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Unique (sorted int64) cloud point indices under pixels (rows, cols), both layers."""
        idx = np.concatenate([layer[rows, cols].reshape(-1) for layer in self.layers()])
        return np.unique(idx[idx >= 0])

    def on_pixels(self) -> np.ndarray:
        """Unique (sorted int64) indices of the cloud points on a pixel, both layers."""
        idx = np.concatenate([layer.reshape(-1) for layer in self.layers()])
        return np.unique(idx[idx >= 0])

    def pixel_of(self, indices: np.ndarray) -> np.ndarray:
        """(N,) flat pixel (row * W + col) under which each point index lies, either layer
        (points on no pixel: an arbitrary one; ask :meth:`on_pixels` first)."""
        flat = np.concatenate([layer.reshape(-1) for layer in self.layers()])
        order = np.argsort(flat, kind="stable")
        pos = np.clip(np.searchsorted(flat[order], indices), 0, len(flat) - 1)
        return order[pos] % self.point_index.size

    def channel(self, name: str) -> np.ndarray:
        """The (H, W) float32 image of channel `name`; raises if the recording lacks it."""
        if name not in CHANNELS:
            raise LidarEnhError(f"unknown channel {name!r}: expected one of {', '.join(CHANNELS)}")
        image = getattr(self, name)
        if image is None:
            have = ", ".join(self.channels_present())
            raise LidarEnhError(
                f"{self.source or 'frame'}: channel {name!r} is absent from this recording "
                f"(it has {have})"
            )
        return image

    def channels_present(self) -> list[str]:
        """Names of the channels this frame has, in the canonical order."""
        return [c for c in CHANNELS if getattr(self, c) is not None]

    def validate(self) -> LidarFrame:
        """Check shapes, dtypes and values against the contract; returns self.

        Raises LidarEnhError naming the source on a wrong shape, NaN/inf, or an empty scan.
        """
        where = self.source or "frame"
        h, w = self.range.shape if self.range.ndim == 2 else (-1, -1)
        if self.range.ndim != 2 or (h, w) != (self.geometry.H, self.geometry.W):
            raise LidarEnhError(
                f"{where}: expected a {self.geometry.H} x {self.geometry.W} range image, "
                f"found shape {self.range.shape}"
            )
        checks = {
            "range": (self.range, (h, w), np.float32),
            "xyz": (self.xyz, (h, w, 3), np.float32),
            "point_index": (self.point_index, (h, w), np.int64),
            "timestamps": (self.timestamps, (w,), np.float64),
        }
        if self.second_index is not None:
            checks["second_index"] = (self.second_index, (h, w), np.int64)
        for name in CHANNELS[1:]:
            if getattr(self, name) is not None:
                checks[name] = (getattr(self, name), (h, w), np.float32)
        for name, (array, shape, dtype) in checks.items():
            if array.shape != shape or array.dtype != dtype:
                raise LidarEnhError(
                    f"{where}: expected {name} of shape {shape} and dtype "
                    f"{np.dtype(dtype).name}, found {array.shape} {array.dtype}"
                )
            if array.dtype.kind == "f" and not np.isfinite(array).all():
                raise LidarEnhError(f"{where}: {name} of scan {self.index} contains NaN or inf")
        if not self.valid.any():
            raise LidarEnhError(f"{where}: scan {self.index} is empty (no pixel has a return)")
        return self
