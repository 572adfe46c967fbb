"""A projection's images (step 5 of the projection's recipe, :mod:`lidarenh.sensor.projection`):
pixel ``(r, c)`` holds the NEAREST of the points that fall into it (ties: the first in the
cloud), found by compiled loops (:mod:`lidarenh.sensor.pixel_kernels`), from each point's row,
column and range (:func:`nearest_per_pixel`), or from the pixels of a scan's returns
(:func:`project_returns`, :mod:`lidarenh.sensor.pixels`).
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
    """

    range: np.ndarray
    xyz: np.ndarray
    point_index: np.ndarray
    geometry: SensorGeometry
    signal: np.ndarray | None = None

    def gather(self, values: np.ndarray) -> np.ndarray:
        """(H, W) float32 image of a per-point value (N,), 0 where a pixel has no point."""
        values = np.asarray(values).reshape(-1)
        return pixel_kernels.gather_values(values, self.point_index.reshape(-1)).reshape(
            self.point_index.shape)


def nearest_per_pixel(geometry: SensorGeometry, xyz, valid, beam, col, rng,
                      intensity) -> Projection:
    """Images keeping, in each pixel, the nearest of the points `valid` (indices into the
    (N, 3) `xyz`) at rows `beam`, columns `col` (float, rounded to the nearest) and ranges
    `rng`; the signal is `intensity` ((N,) or None) of the kept points."""
    h, w = geometry.H, geometry.W
    point_index, range_image, xyz_image = pixel_kernels.nearest_per_pixel(
        np.asarray(beam, dtype=np.int64), np.asarray(col),  # float32 or float64 columns
        np.asarray(rng, dtype=np.float32), np.asarray(valid, dtype=np.int64),
        np.ascontiguousarray(xyz, dtype=np.float32), w, h * w)
    projection = Projection(
        range=range_image.reshape(h, w),
        xyz=xyz_image.reshape(h, w, 3),
        point_index=point_index.reshape(h, w),
        geometry=geometry,
    )
    if intensity is not None:
        projection.signal = projection.gather(np.asarray(intensity, dtype=np.float32))
    return projection


def project_returns(geometry: SensorGeometry, returns: tuple, where: str = "cloud") -> Projection:
    """:func:`lidarenh.sensor.projection.project_unorganized` of the returns of a cloud under a
    :func:`lidarenh.sensor.projection.plain_elevation` geometry: the same images (the
    signal's too), without an (N, 3) array, the rows or the columns in between.

    Args:
        returns: what :func:`lidarenh.sensor.pixel_kernels.split_returns` gives: x, y, z,
            tangent, range, signal (empty: none) and index of the R returns, (R + 1,) each.

    Raises LidarEnhError for a cloud without a return.
    """
    x, y, z, _, rng, values, index = returns
    if x.size < 2:
        raise LidarEnhError(f"{where}: cloud of points has no valid point")
    h, w = geometry.H, geometry.W
    pixel = return_pixels(geometry, returns)  # rows and columns in one pass
    point_index, range_image, xyz_image, signal_image = pixel_kernels.nearest_fill(
        pixel, index, rng, x, y, z, values, w, h)
    return Projection(
        range=range_image.reshape(h, w),
        xyz=xyz_image.reshape(h, w, 3),
        point_index=point_index.reshape(h, w),
        geometry=geometry,
        signal=signal_image.reshape(h, w) if values.size else None,
    )
