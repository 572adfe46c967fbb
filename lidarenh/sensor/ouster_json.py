"""Ouster sensor metadata JSON read without ouster-sdk, as the fields of a geometry.

This module sits below :mod:`lidarenh.sensor.geometry` (it builds no SensorGeometry, so
``SensorGeometry.from_metadata`` can use it without an import cycle): it returns the keyword
fields of :meth:`lidarenh.sensor.geometry.SensorGeometry.from_beams`.

Two layouts exist and both are read:

* current, nested (firmware >= 2.4, ouster-sdk >= 0.8, OSF files, ouster-ros' ``/ouster/metadata``):
  ``beam_intrinsics``, ``lidar_intrinsics``, ``lidar_data_format``, ``config_params``,
  ``sensor_info`` blocks;
* legacy, flat (firmware <= 2.3 ``.json`` files): the same keys at the top level, the data
  format under ``data_format`` (absent before firmware 2.0).

Missing fields get the values ouster-sdk gives them, so the xyz matches its XYZLut: the
lidar-to-sensor transform defaults to Ouster's standard one (z 36.18 mm, x and y flipped) and
the beam origin to the product line's value. One deliberate difference: without a data format
block ouster-sdk assumes the 64-beam Gen1 shifts (18, 12, 6, 0 at 1024 columns) for every
sensor, while here the per-row shift is derived from the beam azimuths (it lines up beams that
point the same way), which is within a column of those on Gen1 units and right on the others.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError, fail

# ouster-sdk's defaults for fields old metadata lacks
DEFAULT_LIDAR_TO_SENSOR_MM = [-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 36.18, 0, 0, 0, 1]
DEFAULT_BEAM_ORIGIN_MM = {"OS-0": 27.67, "OS-1": 15.806, "OS-2": 13.762}
FALLBACK_BEAM_ORIGIN_MM = 12.163  # Gen1 OS-1, what ouster-sdk uses for an unknown product line


def load_metadata_dict(source: object) -> tuple[dict, str]:
    """Return (parsed JSON dict, a name for messages) from a path, JSON text or dict."""
    if isinstance(source, dict):
        return source, "metadata"
    if isinstance(source, bytes):
        source = source.decode("utf-8", errors="replace")
    text, name = None, "metadata"
    looks_like_json = isinstance(source, str) and source.lstrip().startswith("{")
    if isinstance(source, Path) or (isinstance(source, str) and not looks_like_json):
        path = Path(source)
        name = str(path)
        if not path.is_file():
            raise fail(path, "an Ouster metadata JSON file", "no such file")
        text = path.read_text(errors="replace")
    elif isinstance(source, str):
        text = source
    else:
        raise LidarEnhError(
            f"expected Ouster metadata as a path, JSON text or dict, found {type(source).__name__}"
        )
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise LidarEnhError(
            f"{name}: expected Ouster metadata JSON, found invalid JSON "
            f"({exc.msg} at line {exc.lineno})"
        ) from None
    if not isinstance(data, dict):
        raise LidarEnhError(
            f"{name}: expected a JSON object of Ouster metadata, found {type(data).__name__}"
        )
    return data, name


def metadata_fields(source: object) -> dict:
    """Geometry fields from Ouster metadata (path, JSON text or parsed dict): the keyword
    arguments of :meth:`lidarenh.sensor.geometry.SensorGeometry.from_beams`."""
    data, where = load_metadata_dict(source)
    if "beam_intrinsics" in data or "lidar_data_format" in data:
        beams = data.get("beam_intrinsics", {})
        fmt = data.get("lidar_data_format", {})
        lidar = data.get("lidar_intrinsics", {})
        info = data.get("sensor_info", {})
        config = data.get("config_params", {})
    else:  # legacy flat layout
        beams = lidar = info = config = data
        fmt = data.get("data_format", {})
    try:
        altitude = np.asarray(beams["beam_altitude_angles"], dtype=np.float64)
        azimuth = np.asarray(beams["beam_azimuth_angles"], dtype=np.float64)
    except KeyError as exc:
        raise LidarEnhError(
            f"{where}: expected Ouster metadata with {exc.args[0]}, found keys {sorted(data)[:8]}"
        ) from None
    except (TypeError, ValueError):
        raise LidarEnhError(f"{where}: expected beam angles as lists of numbers") from None
    columns, frequency = _columns_and_rate(config, fmt, where)
    model = str(info.get("prod_line", ""))
    if "beam_to_lidar_transform" in beams:
        beam_to_lidar = _mm_to_m(
            _matrix(beams["beam_to_lidar_transform"], "beam_to_lidar_transform", where)
        )
    else:
        origin_mm = beams.get("lidar_origin_to_beam_origin_mm", _default_beam_origin_mm(model))
        beam_to_lidar = beam_origin_transform(float(origin_mm))
    l2s = lidar.get("lidar_to_sensor_transform", DEFAULT_LIDAR_TO_SENSOR_MM)
    window = fmt.get("column_window")
    return {
        "altitude_deg": altitude,
        "azimuth_deg": azimuth,
        "columns": columns,
        "shift": fmt.get("pixel_shift_by_row"),  # None: from the azimuths
        "beam_to_lidar": beam_to_lidar,
        "lidar_to_sensor": _mm_to_m(_matrix(l2s, "lidar_to_sensor_transform", where)),
        "frequency_hz": frequency,
        "model": model,
        "column_window": (int(window[0]), int(window[1])) if window else None,
        "source": where,
    }


def beam_origin_transform(origin_mm: float) -> np.ndarray:
    """(4, 4) float64 beam-to-lidar transform, metres, of a beam origin `origin_mm` from the
    lidar origin along x (the legacy ``lidar_origin_to_beam_origin_mm``)."""
    transform = np.eye(4)
    transform[0, 3] = origin_mm * 1e-3
    return transform


def default_lidar_to_sensor() -> np.ndarray:
    """(4, 4) float64 metres: Ouster's standard lidar-to-sensor transform (x, y flipped,
    z 36.18 mm), what ouster-sdk assumes when metadata lacks one."""
    return _mm_to_m(np.asarray(DEFAULT_LIDAR_TO_SENSOR_MM, dtype=np.float64).reshape(4, 4))


def shifts_from_azimuth(azimuth_deg: np.ndarray, columns: int) -> np.ndarray:
    """(H,) int64 destagger shift that puts beams pointing the same way in one column.

    Beam r fires at encoder angle minus azimuth[r], so it lags by azimuth[r] * W / 360 columns;
    shifting rows by that amount (made non-negative) aligns them.
    """
    lag = np.asarray(azimuth_deg, dtype=np.float64) * columns / 360.0
    return np.round(lag - lag.min()).astype(np.int64)


def _columns_and_rate(config: dict, fmt: dict, where: str) -> tuple[int, float]:
    """(columns per frame, rotation Hz) from the data format and/or ``lidar_mode``."""
    mode = re.search(r"(\d+)x(\d+)", str(config.get("lidar_mode") or ""))
    columns = fmt.get("columns_per_frame") or (int(mode.group(1)) if mode else None)
    frequency = fmt.get("fps") or (int(mode.group(2)) if mode else 10)
    if not columns:
        raise LidarEnhError(
            f"{where}: expected columns_per_frame or lidar_mode in the metadata, found neither"
        )
    return int(columns), float(frequency)


def _default_beam_origin_mm(prod_line: str) -> float:
    """ouster-sdk's beam-origin offset for a product line that metadata does not state."""
    return DEFAULT_BEAM_ORIGIN_MM.get(prod_line[:4].upper(), FALLBACK_BEAM_ORIGIN_MM)


def _matrix(values: object, name: str, where: str) -> np.ndarray:
    m = np.asarray(values, dtype=np.float64).reshape(-1)
    if m.size != 16:
        raise LidarEnhError(f"{where}: expected {name} as 16 numbers, found {m.size}")
    return m.reshape(4, 4)


def _mm_to_m(t: np.ndarray) -> np.ndarray:
    out = t.copy()
    out[:3, 3] *= 1e-3
    return out
