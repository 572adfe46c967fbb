"""Ouster pcap/osf reader on the real ouster-sdk test recordings (skips without ../shared)."""

from __future__ import annotations

import pickle
import shutil
import subprocess
import sys

import numpy as np
import pytest
from ouster import sdk
from ouster.sdk import core

from lidarenh.errors import LidarEnhError
from lidarenh.io.ouster.pcap_osf import find_metadata, open_ouster
from lidarenh.io.recording import Recording
from tests.conftest import shared_path

OS1_PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"
OS1_JSON = "ouster/OS-1-128_v2.3.0_1024x10.json"
OS1_OSF = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf"
OS0_OSF = "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf"
OS0_32_PCAP = "ouster/OS-0-32-U1_v2.2.0_1024x10.pcap"

def _sdk_scans(path, **options):
    """ouster-sdk's own view: (frame_id, staggered scan, sensor info) of every complete scan."""
    source = sdk.open_source(str(path), collate=False, sensor_idx=0, index=True, **options)
    info = source.sensor_info[0]
    return [(s.frame_id, s, info) for (s,) in source if s is not None and s.complete()]


def test_pcap_and_osf_of_the_same_scans_give_the_same_images():
    pcap, osf = open_ouster(shared_path(OS1_PCAP)), open_ouster(shared_path(OS1_OSF))
    assert len(pcap) == len(osf) == 3
    # align by the sensor's frame id; the stamps must then agree too
    common = sorted(set(pcap.frame_ids) & set(osf.frame_ids))
    assert len(common) == 3
    for frame_id in common:
        a = pcap[list(pcap.frame_ids).index(frame_id)]
        b = osf[list(osf.frame_ids).index(frame_id)]
        assert a.stamp_ns == b.stamp_ns
        assert np.abs(a.range - b.range).max() < 0.5e-3  # identical to the mm
        np.testing.assert_array_equal(a.near_ir, b.near_ir)
        np.testing.assert_array_equal(a.reflectivity, b.reflectivity)
        assert a.signal is None and b.signal is None  # RNG15_RFL8_NIR8 has no SIGNAL


def test_os1_pcap_frames_follow_the_contract():
    rec = open_ouster(shared_path(OS1_PCAP))
    assert isinstance(rec, Recording)
    assert rec.metadata_path == shared_path(OS1_JSON)  # found beside it by the prefix rule
    assert (rec.geometry.H, rec.geometry.W) == (128, 1024)
    assert rec.geometry.pixel_shift_by_row[:8].tolist() == [24, 16, 8, 0, 24, 16, 8, 0]
    frames = list(rec)
    for i, frame in enumerate(frames):
        frame.validate()
        assert frame.index == i and frame.channels_present() == ["range", "near_ir", "reflectivity"]
        valid = frame.range > 0
        assert 0.7 < valid.mean() < 0.9
        rows, cols = np.nonzero(valid)
        np.testing.assert_array_equal(frame.point_index[valid], rows * 1024 + cols)
        assert (frame.point_index[~valid] == -1).all()
        np.testing.assert_array_equal(
            frame.xyz.reshape(-1, 3)[frame.point_index[valid]], frame.xyz[valid]
        )
        # per measurement column, one revolution at 10 Hz
        assert frame.timestamps[0] == 0.0
        assert (np.diff(frame.timestamps) > 0).all()
        assert 0.099 < frame.timestamps[-1] < 0.1
    stamps = [f.stamp_ns for f in frames]
    assert np.allclose(np.diff(stamps), 1e8, rtol=1e-3)


def test_images_and_xyz_agree_with_ouster_sdk():
    path = shared_path(OS1_PCAP)
    rec = open_ouster(path)
    for (frame_id, scan, info), frame in zip(
        _sdk_scans(path, meta=[str(rec.metadata_path)]), rec, strict=True
    ):
        assert frame_id == rec.frame_ids[frame.index]
        range_m = core.destagger(info, scan.field("RANGE")) * 1e-3
        np.testing.assert_array_equal(frame.range, range_m.astype(np.float32))
        np.testing.assert_array_equal(
            frame.near_ir, core.destagger(info, scan.field("NEAR_IR")).astype(np.float32)
        )
        sdk_xyz = core.destagger(info, core.XYZLut(info, use_extrinsics=False)(scan.field("RANGE")))
        valid = frame.range > 0
        assert np.linalg.norm(frame.xyz[valid] - sdk_xyz[valid], axis=1).max() < 1e-4


def test_os0_128_osf_has_two_complete_scans_with_four_channels():
    rec = open_ouster(shared_path(OS0_OSF))
    assert len(rec) == 2 and rec.skipped == 1  # the recording starts mid-revolution
    assert rec.geometry.model == "OS-0-128" and rec.geometry.H == 128
    for frame in rec:
        frame.validate()
        assert frame.channels_present() == ["range", "signal", "near_ir", "reflectivity"]
        assert 0.2 < frame.valid.mean() < 0.35  # indoors, most of the sphere is out of range
    facts = rec.describe()
    assert facts["incomplete_scans_skipped"] == 1 and facts["channels_absent"] == []


def test_os0_32_pcap_one_scan():
    rec = open_ouster(shared_path(OS0_32_PCAP))
    assert len(rec) == 1
    frame = rec[0].validate()
    assert frame.shape == (32, 1024)
    assert frame.channels_present() == ["range", "signal", "near_ir", "reflectivity"]
    assert rec[-1].stamp_ns == frame.stamp_ns
    with pytest.raises(IndexError):
        rec[1]
    copy = pickle.loads(pickle.dumps(rec))  # e.g. to a DataLoader worker
    np.testing.assert_array_equal(copy[0].range, frame.range)


def test_kitti_poses_beside_the_pcap_become_ground_truth():
    rec = open_ouster(shared_path(OS1_PCAP))
    gt = rec.ground_truth
    assert gt is not None and len(gt) == 3
    np.testing.assert_array_equal(gt.stamps_ns, [f.stamp_ns for f in rec])
    np.testing.assert_allclose(gt.positions[:, 0], [0.0, 0.2454, 0.4978], atol=1e-3)
    np.testing.assert_allclose(gt.poses[:, 3], [[0, 0, 0, 1]] * 3)
    assert open_ouster(shared_path(OS0_32_PCAP)).ground_truth is None


def test_bad_kitti_side_file_is_one_sentence(tmp_path):
    pcap = tmp_path / "scan.pcap"
    shutil.copy(shared_path(OS0_32_PCAP), pcap)
    shutil.copy(shared_path(OS0_32_PCAP).with_suffix(".json"), tmp_path / "scan.json")
    (tmp_path / "scan_poses_kitti.txt").write_text("1 0 0 0 0 1 0 0 0 0 1\n")
    with pytest.raises(LidarEnhError, match=r"scan_poses_kitti\.txt: expected 12 numbers"):
        open_ouster(pcap)
    (tmp_path / "scan_poses_kitti.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n" * 2)
    with pytest.raises(LidarEnhError, match=r"expected one pose per stamp \(1\), found 2 poses"):
        open_ouster(pcap)


def test_metadata_is_found_by_name_or_given(tmp_path):
    pcap = tmp_path / "OS-1-128_v2.3.0_1024x10_lb_n3.pcap"
    pcap.write_bytes(b"")
    assert find_metadata(pcap) is None
    (tmp_path / "OS-1-128_v2.json").write_text("{}")
    (tmp_path / "OS-1-128_v2.3.0_1024x10.json").write_text("{}")
    (tmp_path / "OS-1-128_v2.3.0_1024x10_lb_n3x.json").write_text("{}")  # not a prefix
    assert find_metadata(pcap).name == "OS-1-128_v2.3.0_1024x10.json"
    (tmp_path / "OS-1-128_v2.3.0_1024x10_lb_n3.json").write_text("{}")
    assert find_metadata(pcap).name == "OS-1-128_v2.3.0_1024x10_lb_n3.json"
    # given explicitly for a pcap whose name has no matching JSON
    lone = tmp_path / "renamed.pcap"
    shutil.copy(shared_path(OS1_PCAP), lone)
    assert len(open_ouster(lone, metadata=shared_path(OS1_JSON))) == 3


def test_pcap_without_metadata_is_one_sentence(tmp_path):
    pcap = tmp_path / "lonely.pcap"
    shutil.copy(shared_path(OS0_32_PCAP), pcap)
    with pytest.raises(
        LidarEnhError, match=r"lonely\.pcap: expected Ouster sensor metadata"
    ) as err:
        open_ouster(pcap)
    assert "\n" not in str(err.value)
    with pytest.raises(LidarEnhError, match="missing.json: expected an Ouster metadata JSON"):
        open_ouster(pcap, metadata=tmp_path / "missing.json")


def test_metadata_of_another_sensor_is_rejected(tmp_path):
    with pytest.raises(LidarEnhError, match=r"found no scan that decodes with OS-0-32"):
        open_ouster(shared_path(OS1_PCAP), metadata=shared_path(OS0_32_PCAP).with_suffix(".json"))


@pytest.mark.parametrize("name", [OS0_32_PCAP, OS1_OSF])
def test_truncated_recording_is_one_sentence(tmp_path, name):
    original = shared_path(name)
    cut = tmp_path / original.name
    data = original.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    if cut.suffix == ".pcap":
        shutil.copy(original.with_suffix(".json"), cut.with_suffix(".json"))
    expected = r"expected (at least one complete Ouster scan|an OSF file with sensor metadata)"
    with pytest.raises(LidarEnhError, match=expected):
        open_ouster(cut)


@pytest.mark.parametrize("suffix", [".pcap", ".osf"])
def test_random_bytes_are_one_sentence(tmp_path, suffix):
    junk = tmp_path / f"junk{suffix}"
    junk.write_bytes(np.random.default_rng(0).bytes(50_000))
    shutil.copy(shared_path(OS0_32_PCAP).with_suffix(".json"), tmp_path / "junk.json")
    with pytest.raises(LidarEnhError, match=r"junk\.(pcap|osf): expected .*cannot read"):
        open_ouster(junk)


def test_missing_file_and_wrong_suffix(tmp_path):
    with pytest.raises(LidarEnhError, match="no such file"):
        open_ouster(tmp_path / "absent.pcap")
    other = tmp_path / "scan.bin"
    other.write_bytes(b"1234")
    with pytest.raises(LidarEnhError, match=r"ending in \.pcap or \.osf"):
        open_ouster(other)


def test_missing_ouster_sdk_says_how_to_install(tmp_path, monkeypatch):
    pcap = tmp_path / "scan.pcap"
    pcap.write_bytes(b"")
    for name in [m for m in sys.modules if m == "ouster" or m.startswith("ouster.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "ouster", None)  # makes `import ouster.sdk` fail
    with pytest.raises(LidarEnhError, match=r'pip install "lidarenh\[ouster\]"'):
        open_ouster(pcap)


def test_importing_lidarenh_does_not_import_ouster_sdk():
    code = (
        "import sys, lidarenh, lidarenh.io.ouster.pcap_osf, lidarenh.sensor.metadata;"
        "print(any(m == 'ouster' or m.startswith('ouster.') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
