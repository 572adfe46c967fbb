"""The geometry of a super-resolved scan: interpolated beams for new rows, azimuths for new columns.

A model that upsamples a native H x W scan by (sy, sx) makes an (sy H) x (sx W) image whose
pixels are rays the sensor never fired. Their directions follow from where each new pixel sits
between native pixels, which depends on how training made low resolution from high:

* ``area`` (k x k block means): native pixel j covers new pixels kj .. kj+k-1 and sits at their
  centre, so new pixel c lies at native position ``(c + 0.5) / k - 0.5`` (as bicubic
  interpolation with ``align_corners=False`` assumes);
* ``beams`` / ``both`` (decimation, native row i = new row k i): new pixel c lies at native
  position ``c / k``.

Beam elevations and azimuth offsets are interpolated linearly over that position (and
extrapolated linearly past the first and last beams); the per-row stagger shift is interpolated
too, its non-integer part moved into the beam azimuth offset, so every new ray's azimuth is the
linear interpolation of its native neighbours' ray azimuths. The beam-origin offset and the
lidar-to-sensor transform stay those of the sensor.
"""

from __future__ import annotations

import numpy as np

from lidarenh.preprocess.degrade import DEGRADATIONS
from lidarenh.sensor.geometry import SensorGeometry


def native_positions(count: int, factor: int, degradation: str) -> np.ndarray:
    """(count * factor,) float64 native row/column position of each new row/column."""
    if degradation not in DEGRADATIONS:
        raise ValueError(f"degradation must be one of {DEGRADATIONS}, got {degradation!r}")
    new = np.arange(count * factor, dtype=np.float64)
    if factor == 1:
        return new
    return (new + 0.5) / factor - 0.5 if degradation == "area" else new / factor


def _interpolate(values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Piecewise-linear `values` (indexed 0..n-1) at positions `at`, extrapolated linearly."""
    values = np.asarray(values, dtype=np.float64)
    if len(values) == 1:
        return np.full(len(at), values[0])
    left = np.clip(np.floor(at).astype(np.int64), 0, len(values) - 2)
    frac = at - left
    return values[left] * (1 - frac) + values[left + 1] * frac


def upsampled_geometry(
    geometry: SensorGeometry, factors: tuple[int, int], degradation: str = "area"
) -> SensorGeometry:
    """Geometry of the (sy H) x (sx W) scan a (sy, sx) super-resolution model outputs.

    Args:
        geometry: the native sensor.
        factors: (row, column) upsampling factors, e.g. (2, 2) or (4, 1).
        degradation: the checkpoint's degradation ("area", "beams", "both"), which says where
            new pixels sit between native ones (module docstring).

    Returns:
        A SensorGeometry whose ``xyz`` turns the upsampled range image (metres) into points.
    """
    sy, sx = (int(factors[0]), int(factors[1]))
    rows = native_positions(geometry.H, sy, degradation)
    altitude = _interpolate(geometry.beam_altitude_deg, rows)
    shift = _interpolate(geometry.pixel_shift_by_row.astype(np.float64), rows)  # native columns
    new_shift = np.rint(shift * sx).astype(np.int64)  # new columns
    # new column c lies at native column c / sx + offset
    offset = native_positions(1, sx, degradation)[0] if sx > 1 else 0.0
    # ray azimuth of native row r, column u: 360 (1 - (u - shift_r) / W) - az_r; keep it linear
    # in the row position while the integer part of the shift lives in new_shift
    azimuth = _interpolate(geometry.beam_azimuth_deg, rows)
    azimuth = azimuth + 360.0 / geometry.W * (offset - shift + new_shift / sx)
    first, last = geometry.column_window
    return SensorGeometry(
        beam_altitude_deg=altitude,
        beam_azimuth_deg=azimuth,
        columns=geometry.W * sx,
        pixel_shift_by_row=new_shift,
        beam_to_lidar=geometry.beam_to_lidar,
        lidar_to_sensor=geometry.lidar_to_sensor,
        frequency_hz=geometry.frequency_hz,
        model=geometry.model,
        column_window=(first * sx, last * sx + sx - 1),
        source=f"{geometry.source} upsampled x{sy}x{sx} ({degradation})".strip(),
    )
