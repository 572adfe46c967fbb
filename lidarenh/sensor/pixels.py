"""The pixel of each return of a scan under a geometry of levelled elevation rings, its row
and column found in one compiled pass over the returns (steps 3-4 of the projection's recipe
for the usual unorganized file, :mod:`lidarenh.sensor.projection`): the row as
:func:`lidarenh.sensor.rows.rows_of_points`, the column as
:meth:`lidarenh.sensor.geometry.SensorGeometry.plain_columns`, without the rows or columns in
between (:func:`lidarenh.sensor.layers.project_returns` fills the images by them).
"""

from __future__ import annotations

import numpy as np

from lidarenh.sensor import azimuth as azimuths
from lidarenh.sensor import pixel_kernels
from lidarenh.sensor.elevation import slope_table
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.tilt import return_tilt_tables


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
