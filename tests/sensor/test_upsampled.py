"""Geometry of super-resolved scans: new rays between the native ones."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.io.sources import open_recording
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.upsampled import native_positions, upsampled_geometry
from tests.conftest import shared_path


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))


def test_positions():
    np.testing.assert_allclose(native_positions(2, 2, "area"), [-0.25, 0.25, 0.75, 1.25])
    np.testing.assert_allclose(native_positions(2, 4, "beams"), np.arange(8) / 4)
    with pytest.raises(ValueError):
        native_positions(2, 2, "bilinear")


def test_staggered_real_sensor_x2_and_beams_x4():
    native = open_recording(shared_path("bags/os1-128-city-3scans.bag"))[0].geometry
    assert native.is_staggered and native.beam_origin_m > 0.01
    area = upsampled_geometry(native, (2, 2), "area")
    assert (area.H, area.W) == (256, 2048) and area.beam_origin_m == native.beam_origin_m
    d = area.ray_directions().reshape(128, 2, 1024, 2, 3).mean(axis=(1, 3))
    # the 2 x 2 new rays of a native pixel surround it (0.35 deg pixel pitch)
    assert _angle_deg(d, native.ray_directions()).max() < 0.02
    beams = upsampled_geometry(native, (4, 1), "beams")
    assert (beams.H, beams.W) == (512, 1024)
    # decimation keeps native beam i as new row 4 i, exactly
    assert _angle_deg(beams.ray_directions()[::4], native.ray_directions()).max() < 1e-4
    # new rows lie between their neighbours, in elevation and in azimuth
    mid = beams.ray_directions()[2::4][:-1]
    halfway = native.ray_directions()[:-1] + native.ray_directions()[1:]
    assert _angle_deg(mid, halfway).max() < 0.01


def test_identity_and_extrapolated_last_beams():
    native = SensorGeometry.from_model("os0-32", columns=512)
    same = upsampled_geometry(native, (1, 1), "area")
    np.testing.assert_allclose(same.ray_directions(), native.ray_directions(), atol=1e-12)
    beams = upsampled_geometry(native, (4, 1), "beams")
    step = np.diff(native.beam_altitude_deg)[-1] / 4
    np.testing.assert_allclose(np.diff(beams.beam_altitude_deg)[-3:], step, rtol=1e-9)
