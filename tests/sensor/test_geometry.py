"""SensorGeometry against ouster-sdk's XYZLut, projection round trips, model table, metadata."""

from __future__ import annotations

import json

import numpy as np
import pytest
from ouster import sdk
from ouster.sdk import core
from rosbags.highlevel import AnyReader

from lidarenh.errors import LidarEnhError
from lidarenh.io.ouster.pcap_osf import open_ouster
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.metadata import parse_metadata
from lidarenh.sensor.models import BEAMS, COLUMNS, FAMILIES
from tests.conftest import shared_path

OS1_PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"
OS1_JSON = "ouster/OS-1-128_v2.3.0_1024x10.json"
OS0_OSF = "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf"
OS0_32_PCAP = "ouster/OS-0-32-U1_v2.2.0_1024x10.pcap"
OS0_32_JSON = "ouster/OS-0-32-U1_v2.2.0_1024x10.json"
LAB_BAG = "bags/os0-128-lab-2scans"
RECORDINGS = [OS1_PCAP, OS0_OSF, OS0_32_PCAP]


def _sdk_xyz(core, info, range_mm: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """ouster-sdk's xyz (metres, destaggered) of a destaggered range image in millimetres."""
    geo_rows = np.arange(len(shift))[:, None]
    staggered = np.empty_like(range_mm)
    w = range_mm.shape[1]
    staggered[geo_rows, (np.arange(w)[None, :] - shift[:, None]) % w] = range_mm
    xyz = core.XYZLut(info, use_extrinsics=False)(np.ascontiguousarray(staggered))
    return core.destagger(info, xyz)


@pytest.mark.parametrize("name", RECORDINGS)
def test_xyz_matches_ouster_sdk_xyzlut(name):
    rec = open_ouster(shared_path(name))
    options = {"meta": [str(rec.metadata_path)]} if rec.metadata_path else {}
    info = sdk.open_source(str(rec.path), collate=False, sensor_idx=0, **options).sensor_info[0]
    geo = rec.geometry
    # every pixel, from 0.3 m to 200 m, not only those with a return in the recording
    range_mm = np.random.default_rng(0).integers(300, 200_000, (geo.H, geo.W)).astype(np.uint32)
    ours = geo.xyz(range_mm * 1e-3).astype(np.float64)
    theirs = _sdk_xyz(core, info, range_mm, geo.pixel_shift_by_row)
    err = np.linalg.norm(ours - theirs, axis=-1)
    assert err.max() < 1e-4  # float32 rounding at 200 m; the contract asks for 1 cm
    frame = rec[0]
    valid = frame.valid
    real = _sdk_xyz(
        core, info, np.round(frame.range * 1000).astype(np.uint32), geo.pixel_shift_by_row
    )
    assert np.linalg.norm(frame.xyz[valid] - real[valid], axis=1).max() < 1e-4


@pytest.mark.parametrize("name", RECORDINGS)
def test_project_round_trips_real_points_to_their_pixel(name):
    frame = open_ouster(shared_path(name))[0]
    geo = frame.geometry
    valid = frame.range > 0.3  # very near returns come from inside the beam-origin circle
    rows, cols = np.nonzero(valid)
    prow, pcol, prange = geo.project(frame.xyz[valid])
    np.testing.assert_array_equal(prow, rows)
    np.testing.assert_array_equal(np.round(pcol).astype(np.int64) % geo.W, cols)
    assert np.abs(pcol - np.round(pcol)).max() < 0.01  # lands on the column centre
    assert np.abs(prange - frame.range[valid]).max() < 1e-4


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("beams", BEAMS)
@pytest.mark.parametrize("columns", COLUMNS)
def test_nominal_models_build_and_project(family, beams, columns):
    geo = SensorGeometry.from_model(f"{family}-{beams}", columns=columns)
    assert (geo.H, geo.W) == (beams, columns) and geo.model == f"OS-{family[2]}-{beams}"
    range_m = np.random.default_rng(beams + columns).uniform(0.5, 80.0, (geo.H, geo.W))
    xyz = geo.xyz(range_m)
    rows, cols, ranges = geo.project(xyz.reshape(-1, 3))
    np.testing.assert_array_equal(rows, np.repeat(np.arange(geo.H), geo.W))
    np.testing.assert_array_equal(
        np.round(cols).astype(np.int64) % geo.W, np.tile(np.arange(geo.W), geo.H)
    )
    np.testing.assert_allclose(ranges, range_m.reshape(-1), atol=1e-4)
    staggered = geo.stagger(range_m)
    np.testing.assert_array_equal(geo.destagger(staggered), range_m)


def test_model_names_and_bad_models():
    assert SensorGeometry.from_model("OS-0-128").H == 128
    assert SensorGeometry.from_model("os2_32", columns=2048).W == 2048
    with pytest.raises(LidarEnhError, match="unknown sensor model"):
        SensorGeometry.from_model("vlp-16")
    with pytest.raises(LidarEnhError, match="columns"):
        SensorGeometry.from_model("os1-64", columns=4096)


def test_legacy_metadata_file():
    geo = SensorGeometry.from_metadata(shared_path(OS1_JSON))
    assert (geo.H, geo.W, geo.frequency_hz, geo.model) == (128, 1024, 10.0, "OS-1-128")
    assert geo.pixel_shift_by_row.tolist() == [24, 16, 8, 0] * 32
    assert geo.beam_to_lidar[0, 3] == pytest.approx(0.015806)
    np.testing.assert_allclose(geo.lidar_to_sensor[:3, 3], [0, 0, 0.03618])
    np.testing.assert_allclose(np.diag(geo.lidar_to_sensor), [-1, -1, 1, 1])
    assert geo.column_window == (0, 1023)


@pytest.mark.parametrize("name", [OS1_JSON, OS0_32_JSON])
def test_legacy_and_nested_forms_of_one_sensor_agree(name):
    """ouster-sdk rewrites a legacy file in the nested format; both give one geometry."""
    legacy_text = shared_path(name).read_text()
    nested_text = core.SensorInfo(legacy_text).to_json_string()
    assert "beam_intrinsics" in json.loads(nested_text) and "beam_intrinsics" not in legacy_text
    legacy, nested = parse_metadata(legacy_text), parse_metadata(nested_text)
    _assert_same_geometry(legacy, nested)


def test_lab_bag_metadata_topic_is_the_osf_sensor():
    """The ROS2 lab bag's /ouster/metadata and the OS0-128 osf describe one sensor."""
    with AnyReader([shared_path(LAB_BAG)]) as reader:
        conns = [c for c in reader.connections if c.topic == "/ouster/metadata"]
        (_, _, raw), *_ = reader.messages(connections=conns)
        text = reader.deserialize(raw, conns[0].msgtype).data
    topic = parse_metadata(text)
    osf = open_ouster(shared_path(OS0_OSF)).geometry
    assert topic.model == osf.model == "OS-0-128"
    assert json.loads(text)["sensor_info"]["prod_sn"] == "122247000785"
    _assert_same_geometry(topic, osf)
    assert topic.beam_to_lidar[0, 3] == pytest.approx(0.027116)
    assert topic.lidar_to_sensor[2, 3] == pytest.approx(0.038195)


def test_missing_fields_get_ouster_sdk_defaults():
    full = json.loads(shared_path(OS0_32_JSON).read_text())
    stripped = {
        k: v
        for k, v in full.items()
        if k not in ("lidar_to_sensor_transform", "lidar_origin_to_beam_origin_mm")
    }
    ours = parse_metadata(stripped)
    info = core.SensorInfo(json.dumps(stripped))
    np.testing.assert_allclose(ours.lidar_to_sensor, _mm_to_m(info.lidar_to_sensor_transform))
    np.testing.assert_allclose(ours.beam_to_lidar, _mm_to_m(info.beam_to_lidar_transform))
    assert ours.beam_to_lidar[0, 3] == pytest.approx(0.02767)  # the OS-0 value


def test_shift_derived_from_azimuth_without_data_format():
    full = json.loads(shared_path(OS1_JSON).read_text())
    no_format = {k: v for k, v in full.items() if k != "data_format"}
    geo = parse_metadata(no_format)
    assert geo.pixel_shift_by_row.tolist() == full["data_format"]["pixel_shift_by_row"]
    assert geo.W == 1024  # from lidar_mode


def test_bad_metadata_is_one_sentence(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(LidarEnhError, match=r"bad\.json: expected Ouster metadata JSON"):
        parse_metadata(bad)
    with pytest.raises(LidarEnhError, match="beam_altitude_angles"):
        parse_metadata({"lidar_mode": "1024x10"})
    with pytest.raises(LidarEnhError, match="columns_per_frame or lidar_mode"):
        parse_metadata({"beam_altitude_angles": [0.0], "beam_azimuth_angles": [0.0]})
    with pytest.raises(LidarEnhError, match="no such file"):
        parse_metadata(tmp_path / "absent.json")


def _assert_same_geometry(a: SensorGeometry, b: SensorGeometry) -> None:
    assert (a.H, a.W, a.frequency_hz, a.model, a.column_window) == (
        b.H,
        b.W,
        b.frequency_hz,
        b.model,
        b.column_window,
    )
    for name in ("beam_altitude_deg", "beam_azimuth_deg", "pixel_shift_by_row"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_allclose(a.beam_to_lidar, b.beam_to_lidar, atol=1e-9)
    np.testing.assert_allclose(a.lidar_to_sensor, b.lidar_to_sensor, atol=1e-9)


def _mm_to_m(matrix) -> np.ndarray:
    m = np.array(matrix, dtype=np.float64).reshape(4, 4)
    m[:3, 3] *= 1e-3
    return m
