"""Stagger and beam-angle estimation on scans made with a known geometry."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.sensor import stagger
from lidarenh.sensor.estimate import choose_model, estimate_geometry, looks_staggered
from lidarenh.sensor.geometry import SensorGeometry


def _scan(geometry: SensorGeometry, seed: int = 0):
    """A staggered organized scan of a random scene: (xyz (H,W,3), valid, range, t)."""
    rng = np.random.default_rng(seed)
    h, w = geometry.H, geometry.W
    # walls 3-40 m away with smooth structure, 10 % dropouts
    rows, cols = np.mgrid[0:h, 0:w]
    ranges = 3.0 + 37.0 * (0.5 + 0.5 * np.sin(cols / 37.0) * np.cos(rows / 11.0)) ** 2
    ranges = np.where(rng.random((h, w)) < 0.1, 0.0, ranges)
    xyz = geometry.xyz(ranges)  # destaggered pixels
    t = (geometry.measurement_columns() * 0.1 / w).astype(np.float64)
    return geometry.stagger(xyz), geometry.stagger(ranges > 0), geometry.stagger(ranges), t


@pytest.mark.parametrize("model", ["os0-128", "os1-64", "os2-32"])
def test_fit_recovers_beam_angles_and_shift(model):
    geo = SensorGeometry.from_model(model)
    xyz, valid, _, _ = _scan(geo)
    h, w = geo.H, geo.W
    fit = stagger.fit_beam_angles(xyz, valid, np.broadcast_to(np.arange(w), (h, w)),
                                  beam_to_lidar=geo.beam_to_lidar,
                                  lidar_to_sensor=geo.lidar_to_sensor)
    np.testing.assert_allclose(fit.beam_altitude_deg, geo.beam_altitude_deg, atol=1e-3)
    np.testing.assert_allclose(fit.beam_azimuth_deg, geo.beam_azimuth_deg, atol=1e-3)
    assert fit.residual_columns < 0.01
    shift = stagger.estimate_pixel_shift(xyz, valid)
    np.testing.assert_array_equal(shift, geo.pixel_shift_by_row)


def test_shift_from_image_in_other_units():
    geo = SensorGeometry.from_model("os1-128")
    _, _, ranges_staggered, _ = _scan(geo)
    image = np.round(geo.destagger(ranges_staggered) * 250.0)  # 4 mm units, like img_node
    shift = stagger.pixel_shift_from_image(ranges_staggered * 1000.0, image)
    np.testing.assert_array_equal(shift, geo.pixel_shift_by_row)


def test_shift_from_times_of_a_destaggered_cloud():
    meta_like = SensorGeometry.from_model("os0-64")
    meta_like.pixel_shift_by_row = np.resize([31, 10, -10, -30], 64)  # firmware 3 signs
    t = meta_like.destagger(np.broadcast_to(np.arange(1024) * 97.6e-6, (64, 1024)))
    np.testing.assert_array_equal(stagger.pixel_shift_from_timestamps(t),
                                  meta_like.pixel_shift_by_row)


def test_estimate_geometry_picks_model_and_detects_stagger():
    geo = SensorGeometry.from_model("os0-128")
    xyz, valid, _, t = _scan(geo)
    t_staggered = geo.stagger(t)
    assert looks_staggered(xyz, valid, t_staggered) is True
    assert looks_staggered(xyz, valid) is True
    assert looks_staggered(geo.destagger(xyz), geo.destagger(valid), t) is False
    est = estimate_geometry(xyz, valid, staggered=True, t=t_staggered)
    assert est.geometry.model == "OS-0-128" and est.ouster_like
    np.testing.assert_array_equal(est.geometry.pixel_shift_by_row, geo.pixel_shift_by_row)
    assert est.geometry.frequency_hz == 10.0
    ranges = np.linalg.norm(geo.destagger(xyz) - geo.ray_origins(), axis=-1) + geo.beam_origin_m
    ranges[~geo.destagger(valid)] = 0
    err = np.linalg.norm(est.geometry.xyz(ranges) - geo.xyz(ranges), axis=-1)
    assert err.max() < 1e-3


def test_columns_that_are_not_ouster_columns_are_rejected():
    geo = SensorGeometry.from_model("os1-64")
    xyz, valid, _, _ = _scan(geo)
    order = np.random.default_rng(0).permutation(geo.W)
    assert looks_staggered(xyz[:, order], valid[:, order]) is None


def test_choose_model_by_field_of_view():
    assert choose_model(128, 91.3) == "os0-128"
    assert choose_model(128, 42.7) == "os1-128"
    assert choose_model(32, 21.0) == "os2-32"
    assert choose_model(16, 30.0) is None
    assert choose_model(64, 200.0) is None
