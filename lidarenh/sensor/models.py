"""Nominal geometry of Ouster models (OS0 / OS1 / OS2 x 32 / 64 / 128 beams).

Values are typical of Gen2 sensors as their metadata reports them: a uniform vertical field of
view (OS0 90 deg, OS1 45 deg, OS2 22.5 deg), beam azimuth offsets repeating every four beams
(about +/-4.2 and +/-1.4 deg on 128-beam units), the destagger shift that follows from them, the
beam-origin offset of the family and Ouster's standard lidar-to-sensor transform, both from the
metadata defaults of :mod:`lidarenh.sensor.ouster_json`. A real unit's metadata always wins.

This module sits below :mod:`lidarenh.sensor.geometry`: :func:`nominal_fields` returns the
keyword fields of ``SensorGeometry.from_beams``; ``SensorGeometry.from_model`` builds it.
"""

from __future__ import annotations

import re

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.ouster_json import (
    DEFAULT_BEAM_ORIGIN_MM,
    beam_origin_transform,
    default_lidar_to_sensor,
)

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


def nominal_fields(name: str, columns: int = 1024, frequency_hz: float = 10.0) -> dict:
    """Fields (``SensorGeometry.from_beams`` keywords) of model `name` at the given mode."""
    family, beams = parse_model_name(name)
    if columns not in COLUMNS:
        raise LidarEnhError(f"sensor {name}: expected columns in {COLUMNS}, found {columns}")
    if frequency_hz not in (10.0, 20.0) or (columns == 2048 and frequency_hz != 10.0):
        raise LidarEnhError(
            f"sensor {name}: {columns} columns run at 10 Hz (512/1024 also 20 Hz), "
            f"found {frequency_hz} Hz"
        )
    fov, origin_mm = FAMILIES[family]
    return {
        "altitude_deg": np.linspace(fov / 2, -fov / 2, beams),
        "azimuth_deg": np.resize(np.asarray(AZIMUTH_PATTERN[beams]), beams),
        "columns": columns,
        "beam_to_lidar": beam_origin_transform(origin_mm),
        "lidar_to_sensor": default_lidar_to_sensor(),
        "frequency_hz": frequency_hz,
        "model": f"OS-{family[2]}-{beams}",
        "source": "model table",
    }


# beams of spinning lidars other than Ouster's, by the name a user would write (lower case,
# without spaces, dashes or underscores)
SPINNING_BEAMS = {
    "hdl32e": 32, "hdl64e": 64, "hdl64es2": 64, "hdl64es3": 64, "vlp16": 16, "puck": 16,
    "vlp32c": 32, "vlp32": 32, "vls128": 128, "alphaprime": 128,
    "pandar40": 40, "pandar40p": 40, "pandar64": 64, "pandarqt": 64, "pandarqt64": 64,
    "pandarqt128": 128, "qt128": 128, "pandarxt32": 32, "xt32": 32, "pandarxt16": 16,
    "pandar128": 128, "at128": 128, "rs16": 16, "rs32": 32, "rsbpearl": 32, "rshelios": 32,
    "rsruby": 128,
}


def beam_count(sensor: str | dict) -> int:
    """The ring count of a sensor named by the user: a model name (``"OS0-64"``, ``"HDL-64E"``,
    ``"VLP-16"``, ``"Pandar64"``, ``"QT128"``, ...), or ``{beams: N}`` / ``{model: name}``."""
    if isinstance(sensor, dict):
        unknown = sorted(set(sensor) - {"beams", "model"})
        if unknown or not sensor:
            raise LidarEnhError(f"sensor: expected {{beams: N}} or {{model: name}}, found keys "
                                f"{', '.join(unknown) or 'none'}")
        if "beams" in sensor:
            try:
                return int(sensor["beams"])
            except (TypeError, ValueError):
                raise LidarEnhError(f"sensor: expected beams as a whole number, found "
                                    f"{sensor['beams']!r}") from None
        sensor = str(sensor["model"])
    key = re.sub(r"[\s_\-]", "", str(sensor).lower())
    if key in SPINNING_BEAMS:
        return SPINNING_BEAMS[key]
    try:
        return parse_model_name(str(sensor))[1]
    except LidarEnhError:
        known = "OS0/OS1/OS2-32/64/128, HDL-32E, HDL-64E, VLP-16, VLP-32C, VLS-128, Pandar64, " \
                "QT128, XT32, ..."
        raise LidarEnhError(f"unknown sensor {sensor!r}: expected a model ({known}) or "
                            f"{{beams: N}}") from None
