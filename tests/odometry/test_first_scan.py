"""RecordingSpec.first_scan: the downstream score on a recording's later scans (e.g. the
scans a model held out), on the real BALM cloud folder (64 x 2048, 2 Hz, its own poses)."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.odometry.registration import MethodRun, _baseline_clouds, baseline_cloud
from lidarenh.odometry.scans import open_for_odometry
from lidarenh.odometry.settings import OdometrySettings, RecordingSpec
from tests.conftest import shared_path

BALM = "real/balm-os0-64-70scans"
CITY = "bags/os1-128-city-3scans.bag"


def test_first_scan_evaluates_the_later_scans_with_their_ground_truth():
    path = str(shared_path(BALM))
    rec = open_for_odometry(RecordingSpec(path, first_scan=66), deskew=False)
    assert (rec.start, rec.scans) == (66, 4)  # 70 scans: 66..69
    stamps = [frame.stamp_ns for frame in rec.frames()]
    assert stamps == [rec.source[i].stamp_ns for i in range(66, 70)]
    assert rec.first.stamp_ns == stamps[0]
    # the baselines read the same scans as the sampled methods
    clouds = list(_baseline_clouds(rec, OdometrySettings(), MethodRun("raw", "baseline",
                                                                      "baselines"), 0))
    assert len(clouds) == 4
    for cloud, i in zip(clouds, (66, 67, 68, 69), strict=True):
        expected = baseline_cloud(rec.source[i], OdometrySettings(), "raw")
        assert np.array_equal(cloud[0], expected[0]) and len(cloud[0]) > 1000
    gt = rec.relative_ground_truth(stamps)
    assert np.allclose(gt[0], np.eye(4)) and np.linalg.norm(gt[-1][:3, 3]) > 0.05
    capped = open_for_odometry(RecordingSpec(path, first_scan=60, max_scans=3), deskew=False)
    assert [f.stamp_ns for f in capped.frames()] == [rec.source[i].stamp_ns for i in (60, 61, 62)]


@pytest.mark.parametrize("first", [-1, 3])
def test_first_scan_outside_the_recording_is_one_sentence(first):
    city = str(shared_path(CITY))  # 3 scans
    expected = r"os1-128-city-3scans.bag: expected first_scan in 0\.\.2, found"
    with pytest.raises(LidarEnhError, match=expected):
        open_for_odometry(RecordingSpec(city, first_scan=first), deskew=False)


def test_first_scan_leaving_one_scan_is_refused():
    with pytest.raises(LidarEnhError, match="at least 2 scans for odometry, found 1"):
        open_for_odometry(RecordingSpec(str(shared_path(CITY)), first_scan=2), deskew=False)


def test_stride_takes_every_nth_scan_from_first_scan():
    path = str(shared_path(BALM))
    rec = open_for_odometry(RecordingSpec(path, first_scan=50, stride=7), deskew=False)
    assert rec.scans == 3  # 50, 57, 64 (71 is past the 70 scans)
    assert [f.stamp_ns for f in rec.frames()] == [rec.source[i].stamp_ns for i in (50, 57, 64)]
    capped = open_for_odometry(RecordingSpec(path, stride=20, max_scans=2), deskew=False)
    assert [f.index for f in capped.frames()] == [0, 20]
    with pytest.raises(LidarEnhError, match="expected stride >= 1, found 0"):
        open_for_odometry(RecordingSpec(path, stride=0), deskew=False)


def test_paths_name_environment_variables(monkeypatch):
    monkeypatch.setenv("LIDARENH_TEST_DATA", str(shared_path("bags")))
    rec = open_for_odometry(RecordingSpec("${LIDARENH_TEST_DATA}/os1-128-city-3scans.bag"),
                            deskew=False)
    assert rec.scans == 3
    monkeypatch.delenv("LIDARENH_TEST_DATA")
    with pytest.raises(LidarEnhError, match="expected the environment variable "
                       "LIDARENH_TEST_DATA to be set"):
        open_for_odometry(RecordingSpec("${LIDARENH_TEST_DATA}/x.bag"), deskew=False)
