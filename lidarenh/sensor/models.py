"""Nominal geometry of Ouster models (OS0 / OS1 / OS2 x 32 / 64 / 128 beams).

Values are typical of Gen2 sensors as their metadata reports them: a uniform vertical field of
view (OS0 90 deg, OS1 45 deg, OS2 22.5 deg), beam azimuth offsets repeating every four beams
(about +/-4.2 and +/-1.4 deg on 128-beam units), the destagger shift that follows from them, the
beam-origin offset of the family and the 36.18 mm lidar-to-sensor height. A real unit's
metadata always wins over these.
"""

from __future__ import annotations

import re

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.metadata import DEFAULT_BEAM_ORIGIN_MM, shifts_from_azimuth

# family -> (vertical field of view in degrees, lidar origin to beam origin in mm); the beam
# origins are the product-line defaults that metadata parsing also falls back to
FAMILIES = {
    f"os{n}": (fov, DEFAULT_BEAM_ORIGIN_MM[f"OS-{n}"])
    for n, fov in ((0, 90.0), (1, 45.0), (2, 22.5))
}
BEAMS = (32, 64, 128)
COLUMNS = (512, 1024, 2048)
# Beam azimuth offsets (deg) repeating every 4 rows; larger spacing on fewer beams.
AZIMUTH_PATTERN = {
    128: (4.22, 1.41, -1.40, -4.22),
    64: (3.1, 0.9, -1.3, -3.1),
    32: (2.8, 0.9, -0.9, -2.8),
}


def parse_model_name(name: str) -> tuple[str, int]:
    """``"os0-128"``, ``"OS-0-128"``, ``"OS0_128"`` -> (``"os0"``, 128)."""
    m = re.fullmatch(r"os-?([012])[-_ ]?(32|64|128)(?:[-_].*)?", name.strip().lower())
    if not m:
        known = ", ".join(f"{f}-{b}" for f in FAMILIES for b in BEAMS)
        raise LidarEnhError(f"unknown sensor model {name!r}: expected one of {known}")
    return f"os{m.group(1)}", int(m.group(2))


def nominal_geometry(name: str, columns: int = 1024, frequency_hz: float = 10.0) -> SensorGeometry:
    """Nominal :class:`SensorGeometry` of model `name` at `columns` x `frequency_hz`."""
    family, beams = parse_model_name(name)
    if columns not in COLUMNS:
        raise LidarEnhError(f"sensor {name}: expected columns in {COLUMNS}, found {columns}")
    if frequency_hz not in (10.0, 20.0) or (columns == 2048 and frequency_hz != 10.0):
        raise LidarEnhError(
            f"sensor {name}: {columns} columns run at 10 Hz (512/1024 also 20 Hz), "
            f"found {frequency_hz} Hz"
        )
    fov, origin_mm = FAMILIES[family]
    altitude = np.linspace(fov / 2, -fov / 2, beams)
    azimuth = np.resize(np.asarray(AZIMUTH_PATTERN[beams]), beams)
    shift = shifts_from_azimuth(azimuth, columns)
    beam_to_lidar = np.eye(4)
    beam_to_lidar[0, 3] = origin_mm * 1e-3
    lidar_to_sensor = np.diag([-1.0, -1.0, 1.0, 1.0])
    lidar_to_sensor[2, 3] = 0.03618
    return SensorGeometry(
        beam_altitude_deg=altitude,
        beam_azimuth_deg=azimuth,
        columns=columns,
        pixel_shift_by_row=shift,
        beam_to_lidar=beam_to_lidar,
        lidar_to_sensor=lidar_to_sensor,
        frequency_hz=frequency_hz,
        model=f"OS-{family[2]}-{beams}",
        source="model table",
    )
