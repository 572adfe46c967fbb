"""Parse Ouster sensor metadata JSON (legacy flat and current nested formats) without ouster-sdk."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.geometry import SensorGeometry


def load_metadata_dict(source: object) -> tuple[dict, str]:
    """Return (parsed JSON dict, a name for messages) from a path, JSON text or dict."""
    if isinstance(source, dict):
        return source, "metadata"
    if isinstance(source, bytes):
        source = source.decode("utf-8", errors="replace")
    text, name = None, "metadata"
    if isinstance(source, Path) or (isinstance(source, str) and not source.lstrip().startswith("{")):
        path = Path(source)
        name = str(path)
        if not path.is_file():
            raise LidarEnhError(f"{path}: expected an Ouster metadata JSON file, found no such file")
        text = path.read_text(errors="replace")
    elif isinstance(source, str):
        text = source
    else:
        raise LidarEnhError(f"expected Ouster metadata as a path, JSON text or dict, found {type(source).__name__}")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise LidarEnhError(f"{name}: expected Ouster metadata JSON, found invalid JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(data, dict):
        raise LidarEnhError(f"{name}: expected a JSON object of Ouster metadata, found {type(data).__name__}")
    return data, name


def _matrix(values: object, name: str, where: str) -> np.ndarray:
    m = np.asarray(values, dtype=np.float64).reshape(-1)
    if m.size != 16:
        raise LidarEnhError(f"{where}: expected {name} as 16 numbers, found {m.size}")
    return m.reshape(4, 4)


def _mm_to_m(t: np.ndarray) -> np.ndarray:
    out = t.copy()
    out[:3, 3] *= 1e-3
    return out


def parse_metadata(source: object) -> SensorGeometry:
    """SensorGeometry from Ouster metadata; see :meth:`SensorGeometry.from_metadata`."""
    data, where = load_metadata_dict(source)
    if "beam_intrinsics" in data or "lidar_data_format" in data:
        beams = data.get("beam_intrinsics", {})
        fmt = data.get("lidar_data_format", {})
        lidar = data.get("lidar_intrinsics", {})
        info = data.get("sensor_info", {})
        config = data.get("config_params", {})
    else:  # legacy flat layout (firmware <= 2.3), optional "data_format" block
        beams = lidar = info = config = data
        fmt = data.get("data_format", {})
    try:
        altitude = beams["beam_altitude_angles"]
        azimuth = beams["beam_azimuth_angles"]
    except KeyError as exc:
        raise LidarEnhError(f"{where}: expected Ouster metadata with {exc.args[0]}, found keys {sorted(data)[:8]}") from None
    h = len(altitude)
    mode = str(config.get("lidar_mode", data.get("lidar_mode", "")))
    columns = fmt.get("columns_per_frame")
    frequency = 10.0
    if "x" in mode:
        cols_s, hz_s = mode.split("x", 1)
        columns = columns or int(cols_s)
        frequency = float(hz_s)
    if not columns:
        raise LidarEnhError(f"{where}: expected columns_per_frame or lidar_mode in the metadata, found neither")
    shift = fmt.get("pixel_shift_by_row")
    if shift is None:
        shift = np.zeros(h, dtype=np.int64)
    if "beam_to_lidar_transform" in beams:
        beam_to_lidar = _mm_to_m(_matrix(beams["beam_to_lidar_transform"], "beam_to_lidar_transform", where))
    else:
        beam_to_lidar = np.eye(4)
        beam_to_lidar[0, 3] = float(beams.get("lidar_origin_to_beam_origin_mm", 0.0)) * 1e-3
    l2s = lidar.get("lidar_to_sensor_transform")
    lidar_to_sensor = _mm_to_m(_matrix(l2s, "lidar_to_sensor_transform", where)) if l2s is not None else np.eye(4)
    window = fmt.get("column_window")
    return SensorGeometry(
        beam_altitude_deg=altitude,
        beam_azimuth_deg=azimuth,
        columns=int(columns),
        pixel_shift_by_row=shift,
        beam_to_lidar=beam_to_lidar,
        lidar_to_sensor=lidar_to_sensor,
        frequency_hz=frequency,
        model=str(info.get("prod_line", "")),
        column_window=(int(window[0]), int(window[1])) if window else None,
        source=where,
    )
