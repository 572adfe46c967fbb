"""The images of a projected cloud: the nearest point of each pixel and a second-return layer.

Pixel ``(r, c)`` holds the NEAREST of the points that fall into it (``point_index``); the
second-return layer (``second_index``) the nearest of the others (exact copies of the first
left out). One pixel holds two returns where the cloud's points lie behind one another as
seen from the sensor's origin: a motion-compensated sweep (nuScenes) moves each point by the
sensor's pose at its firing, so one laser's points of two moments, or of both ends of a turn
that runs past 360 deg, share a pixel. The images (range, xyz, channels) show the first layer;
the sampler takes the points of both (:meth:`lidarenh.io.frame.LidarFrame.indices_under`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor import pixel_kernels
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.pixels import return_pixels


@dataclass
class Projection:
    """A cloud projected to an H x W image.

    Attributes:
        range: (H, W) float32 metres, 0 = no point.
        xyz: (H, W, 3) float32 metres, the kept point of each pixel, 0 where none.
        point_index: (H, W) int64 index of the kept point in the input cloud, -1 where none.
        geometry: the sensor geometry the pixels are defined by.
        signal: (H, W) float32 intensity of the kept point, when intensities were given.
        second_index: (H, W) int64 the second-return layer: index of the nearest of the
            other points that fell into the pixel, -1 where none.
    """

    range: np.ndarray
    xyz: np.ndarray
    point_index: np.ndarray
    geometry: SensorGeometry
    signal: np.ndarray | None = None
    second_index: np.ndarray | None = None

    def gather(self, values: np.ndarray) -> np.ndarray:
        """(H, W) float32 image of a per-point value (N,), 0 where a pixel has no point."""
        values = np.asarray(values).reshape(-1)
        return pixel_kernels.gather_values(values, self.point_index.reshape(-1)).reshape(
            self.point_index.shape)


def project_returns(geometry: SensorGeometry, returns: tuple, where: str = "cloud") -> Projection:
    """:func:`project_unorganized` of the returns of a cloud under a :func:`plain_elevation`
    geometry: the same images (the signal's too), without an (N, 3) array, the rows or the
    columns in between.

    Args:
        returns: what :func:`lidarenh.sensor.pixel_kernels.split_returns` gives: x, y, z,
            tangent, range, signal (empty: none) and index of the R returns, (R + 1,) each.

    Raises LidarEnhError for a cloud without a return.
    """
    x, y, z, slope, rng, values, index = returns
    if x.size < 2:
        raise LidarEnhError(f"{where}: cloud of points has no valid point")
    h, w = geometry.H, geometry.W
    pixel = return_pixels(geometry, returns)
    point_index, range_image, xyz_image, signal_image = pixel_kernels.nearest_fill(
        pixel, index, rng, x, y, z, values, w, h)
    second = pixel_kernels.second_fill(pixel, index, rng, point_index, range_image, w,
                                       rng.size - 1)
    return Projection(
        range=range_image.reshape(h, w),
        xyz=xyz_image.reshape(h, w, 3),
        point_index=point_index.reshape(h, w),
        geometry=geometry,
        signal=signal_image.reshape(h, w) if values.size else None,
        second_index=second.reshape(h, w),
    )


def nearest_layers(geometry, xyz, valid, beam, col, rng, intensity) -> Projection:
    """Images keeping, in each pixel, the nearest of the points `valid` that fall into it
    (ties: the first in the cloud), by compiled loops (lidarenh.sensor.pixel_kernels)."""
    h, w = geometry.H, geometry.W
    beam, col = np.asarray(beam, dtype=np.int64), np.asarray(col)  # float32 or 64 columns
    rng, valid = np.asarray(rng, dtype=np.float32), np.asarray(valid, dtype=np.int64)
    point_index, range_image, xyz_image = pixel_kernels.nearest_per_pixel(
        beam, col, rng, valid, np.ascontiguousarray(xyz, dtype=np.float32), w, h * w)
    pixel = pixel_kernels.padded_pixels(beam, col, w, w + pixel_kernels.ROW_PAD)
    second = pixel_kernels.second_fill(pixel, valid, rng, point_index, range_image, w,
                                       valid.size)
    projection = Projection(
        range=range_image.reshape(h, w),
        xyz=xyz_image.reshape(h, w, 3),
        point_index=point_index.reshape(h, w),
        geometry=geometry,
        second_index=second.reshape(h, w),
    )
    if intensity is not None:
        projection.signal = projection.gather(np.asarray(intensity, dtype=np.float32))
    return projection
