"""The pixels of an unorganized cloud's points and the images they fill (step 5 of the
projection's recipe, :mod:`lidarenh.sensor.projection`).

Pixel ``(r, c)`` holds the NEAREST of the points that fall into it (ties: the first in the
cloud), found by compiled loops (:mod:`lidarenh.sensor.pixel_kernels`):
:func:`nearest_per_pixel` from each point's row, column and range; :func:`fill_returns` from
the pixels of :func:`return_pixels`, which finds row and column of each return in one pass
under a geometry whose rows are levelled elevation rings (the usual unorganized file).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.sensor import azimuth as azimuths
from lidarenh.sensor import pixel_kernels
from lidarenh.sensor.elevation import slope_table
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.tilt import return_tilt_tables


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


def return_pixels(geometry: SensorGeometry, returns: tuple) -> np.ndarray:
    """(R,) int32 padded pixel ``row * (W + ROW_PAD) + column`` of each of the R returns
    (:func:`lidarenh.sensor.pixel_kernels.split_returns`) under a plain-elevation geometry
    (:func:`lidarenh.sensor.projection.plain_elevation`): :func:`pixels_of_returns` with the
    geometry's rings, azimuth phases and width."""
    x, y, _, slope, rng, _, _ = returns
    w = geometry.W
    phase = np.deg2rad(geometry.beam_azimuth_deg).astype(np.float32)  # as plain_columns
    return pixels_of_returns(geometry.beam_altitude_deg, phase, w, w + pixel_kernels.ROW_PAD,
                             x, y, slope, rng)


def pixels_of_returns(altitude_deg: np.ndarray, phase_rad: np.ndarray, w: int, stride: int,
                      x: np.ndarray, y: np.ndarray, slope: np.ndarray, ranges: np.ndarray):
    """(N,) int32 padded pixel ``row * stride + column`` of points: the row as
    :func:`lidarenh.sensor.rows.rows_of_points`, the column of a plain spherical geometry of
    width `w` whose rings have the azimuth phases `phase_rad` ((H,) float32), as
    :meth:`lidarenh.sensor.geometry.SensorGeometry.plain_columns` rounded to the nearest.

    Args:
        x, y, slope, ranges: contiguous (N + 1,) float32 x, y (m), elevation tangent and
            range (m) whose last entry is not a point (the empty pixel's of
            :func:`lidarenh.sensor.pixel_kernels.split_returns`).
    """
    n = x.size - 1
    x, y, slope, ranges = x[:n], y[:n], slope[:n], ranges[:n]
    altitude = np.asarray(altitude_deg, dtype=np.float64)
    tables = return_tilt_tables(altitude, x, y, slope, ranges)  # the fit on exact azimuths
    return azimuths.pixels(x, y, slope, ranges, tables, *slope_table(altitude), phase_rad, w,
                           stride)


def fill_returns(geometry: SensorGeometry, pixel: np.ndarray, returns: tuple) -> Projection:
    """The images of the returns (:func:`lidarenh.sensor.pixel_kernels.split_returns`) at
    their padded pixels `pixel` (:func:`return_pixels`), the signal's too when they have one."""
    x, y, z, _, rng, values, index = returns
    h, w = geometry.H, geometry.W
    point_index, range_image, xyz_image, signal_image = pixel_kernels.nearest_fill(
        pixel, index, rng, x, y, z, values, w, h)
    return Projection(
        range=range_image.reshape(h, w),
        xyz=xyz_image.reshape(h, w, 3),
        point_index=point_index.reshape(h, w),
        geometry=geometry,
        signal=signal_image.reshape(h, w) if values.size else None,
    )
