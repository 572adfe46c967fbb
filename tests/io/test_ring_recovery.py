"""Ring recovery on scans it was never fitted on, scans that would stop a recording, and the
warning when a projection is broken (issue 30), on real recordings."""

from __future__ import annotations

import re
import shutil
import warnings

import numpy as np
import pytest

from lidarenh.errors import ConfigError, LidarEnhError, LidarEnhWarning
from lidarenh.io.clouds.files import read_cloud
from lidarenh.io.clouds.pcd import write_pcd
from lidarenh.io.clouds.quality import cloud_returns, kept_percent, ring_steps_off
from lidarenh.io.sources import open_recording
from lidarenh.sensor.rings import ELEVATION, RING_BY_RING, ring_order
from tests.conftest import shared_path

BALM = "real/balm-os0-64-70scans"
KITTI = "spinning/kitti-raw-intensity"


@pytest.mark.slow  # ~25 s each: fits 24 scans in levelling rounds, projects 35
@pytest.mark.parametrize("fit_on, held", [("0-34", "35-69"), ("35-69", "0-34")])
def test_balm_rings_fitted_on_one_half_hold_on_the_other(fit_on, held):
    with warnings.catch_warnings():
        warnings.simplefilter("error", LidarEnhWarning)  # nothing to warn about
        rec = open_recording(shared_path(BALM), fit_on=fit_on, scans=held)
        kept, steps = [], []
        for frame in rec:
            kept.append(kept_percent(frame, distinct=False))
            steps.append(ring_steps_off(frame))
    assert (rec.geometry.H, rec.geometry.W, rec.geometry.rows_from) == (64, 2048, ELEVATION)
    assert len(kept) == 35
    # before: fitted on 35-69 it found 83 rows; 0-34 then kept 84.7 % (median), with 5.6 %
    # of the ring steps off
    assert min(kept) >= 97.0 and max(steps) <= 1.0


def test_the_width_holds_when_the_fit_scans_are_all_moving():
    # scans 53-69 turn while they sweep: the first one's deskewed azimuth steps said 2112
    # columns; the median scan's says the sensor's 2048
    rec = open_recording(shared_path(BALM), fit_on="53-69", scans="0")
    assert (rec.geometry.H, rec.geometry.W) == (64, 2048)


def test_a_ring_model_fitted_on_some_scans_is_applied_to_others():
    fitted = open_recording(shared_path(BALM), fit_on="0-3", scans="0:4")
    other = open_recording(shared_path(BALM), geometry=fitted.geometry, scans=[60, 61])
    assert other.geometry is fitted.geometry and len(other) == 2
    assert other.files == [fitted.files[0].parent / f.name for f in other.files]
    assert other.files[0].name == sorted(p.name for p in other.files[0].parent.iterdir()
                                         if p.suffix == ".pcd")[60]
    frame = other[1]
    assert frame.shape == (64, 2048) and frame.stamp_ns == other.stamps_ns[1]


def test_the_ring_count_can_be_named(capsys):
    from lidarenh.cli import main

    path = shared_path(BALM)
    for named in ({"beams": 64}, {"sensor": "OS0-64"}, {"sensor": {"beams": 64}}):
        assert open_recording(path, fit_on="40-43", scans="44", **named).geometry.H == 64
    with pytest.raises(ConfigError, match="expected one ring count, found beams 32, sensor 64"):
        open_recording(path, beams=32, sensor="OS0-64")
    with pytest.raises(LidarEnhError, match="unknown sensor 'HDL-65'"):
        open_recording(path, sensor="HDL-65")
    # KITTI's firing order says 64 rings: naming 32 is one sentence, exit 2
    assert main(["info", str(shared_path(KITTI)), "--beams", "32"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "expected 32 rows as asked, found 64 rings" in err[0]


def test_runs_of_scans_that_disagree_on_the_rings_say_so(tmp_path):
    # 8 scans of Hilti's 32-beam sensor, the last 4 with heights above the sensor stretched
    # by 15 % (another sensor, its upper rings wider apart): 32 rings each, in patterns that
    # no tilt makes agree (a stretch of all of them would: a scan's tilt has a sin e term)
    folder = tmp_path / "two-sensors"
    folder.mkdir()
    clouds = sorted((shared_path("spinning/hilti") / "clouds").glob("*.pcd"),
                    key=lambda p: int(p.stem))[20:28]
    for i, src in enumerate(clouds):
        cloud = read_cloud(src)[["x", "y", "z"]].copy()
        if i >= 4:
            cloud["z"] = np.where(cloud["z"] > 0, cloud["z"] * 1.15, cloud["z"])
        write_pcd(folder / f"{i}.pcd", cloud)
    with pytest.warns(LidarEnhWarning) as seen:
        try:
            open_recording(folder, fit_scans=8)
        except LidarEnhError as exc:  # no one ring set fits both: that is said too
            assert "expected rings" in str(exc)
    stable = [str(w.message) for w in seen if "not stable" in str(w.message)]
    assert len(stable) == 1 and "--beams" in stable[0]
    # the same 8 scans unstretched agree: no warning
    for i, src in enumerate(clouds[4:], start=4):
        write_pcd(folder / f"{i}.pcd", read_cloud(src)[["x", "y", "z"]].copy())
    with warnings.catch_warnings():
        warnings.simplefilter("error", LidarEnhWarning)
        assert open_recording(folder, fit_scans=8).geometry.H == 32


def test_a_truncated_scan_is_skipped_and_counted(tmp_path, capsys):
    from lidarenh.cli import main

    folder = tmp_path / "kitti"
    folder.mkdir()
    sources = sorted((shared_path(KITTI) / "clouds").glob("*.pcd"))[:3]
    for src in sources:
        shutil.copy(src, folder / src.name)
    blob = (folder / sources[1].name).read_bytes()
    (folder / sources[1].name).write_bytes(blob[: len(blob) // 2])  # half written
    with pytest.warns(LidarEnhWarning, match=f"{sources[1].name}: scan skipped .*truncated"):
        rec = open_recording(folder)
    assert [f.name for f in rec.files] == [sources[0].name, sources[2].name]
    assert all(frame.validate() for frame in rec) and len(rec.skipped) == 1
    assert main(["info", str(folder)]) == 0
    out = capsys.readouterr().out
    assert f"1 unreadable scan(s): {sources[1].name}" in out
    assert re.search(r"^scans: +2$", out, re.MULTILINE)
    for src in sources:  # none readable: one sentence, exit 2
        (folder / src.name).write_bytes(src.read_bytes()[:1000])
    assert main(["info", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "expected at least one readable point cloud file" in err[-1]


def test_a_scan_with_one_ring_too_many_in_its_firing_order_is_mended(tmp_path):
    folder = tmp_path / "kitti"
    folder.mkdir()
    sources = sorted((shared_path(KITTI) / "clouds").glob("*.pcd"))[:3]
    for src in sources:
        shutil.copy(src, folder / src.name)
    # the last laser's turn runs on past the scan's start (a revolution's wrap): its first
    # 40 points again at the end of the file, a 65th piece in the firing order
    cloud = read_cloud(sources[1])
    order = ring_order(np.stack([cloud[n] for n in "xyz"], -1))
    assert (order.count, order.mended) == (64, 0)
    returns = np.flatnonzero(order.rows >= 0)
    lasers = order.rows[returns]
    last_start = returns[np.flatnonzero(lasers != lasers[-1])[-1] + 1]  # the last laser's turn
    write_pcd(folder / sources[1].name, np.concatenate([cloud, cloud[last_start:last_start + 40]]))
    with pytest.warns(LidarEnhWarning, match="65 rings in the firing order, mended to 64"):
        rec = open_recording(folder)
        frames = [frame.validate() for frame in rec]
    assert (rec.geometry.H, rec.geometry.rows_from) == (64, RING_BY_RING) and len(frames) == 3
    assert kept_percent(frames[1]) >= 97.0


def test_a_broken_projection_warns_once_with_its_cause_and_a_good_one_does_not():
    path = shared_path(BALM)
    with warnings.catch_warnings():
        warnings.simplefilter("error", LidarEnhWarning)
        good = open_recording(path, fit_on="0-5", scans="6-7")
        for frame in good:
            frame.validate()
    assert "0 of 2 scans checked broken" in good.describe()["ring_check"]
    # 32 rows for 64 rings: two rings a row, half the points lost to collisions
    with pytest.warns(LidarEnhWarning) as seen:
        broken = open_recording(path, fit_on="0-5", scans="6-7", beams=32)
        for frame in broken:
            frame.validate()
    lines = [str(w.message) for w in seen if "keeps" in str(w.message)]
    assert len(lines) == 1 and "points lost to pixel collisions" in lines[0]
    assert "32 rows" in lines[0] and "--beams" in lines[0]
    assert "2 of 2 scans checked broken" in broken.describe()["ring_check"]


def test_an_eval_config_names_the_sensor_through_the_recording_options():
    from lidarenh.odometry.scans import open_for_odometry
    from lidarenh.odometry.settings import RecordingSpec

    spec = RecordingSpec(str(shared_path(BALM)), max_scans=2,
                         options={"sensor": {"beams": 64}, "fit_on": "0-3", "scans": "4-5"})
    rec = open_for_odometry(spec, deskew=False)
    assert rec.source.geometry.H == 64 and rec.scans == 2


NUSCENES = "spinning/nuscenes"


def _nuscenes_with_rings(folder, variant: str, scans: str = "0:3") -> None:
    """nuScenes sweeps (HDL-32E, firing by firing) written as clouds x y z ring, the ring of
    each point its laser in the firing (0 = lowest), in the file's order, shuffled, or with
    10 % of the points dropped."""
    folder.mkdir()
    rng = np.random.default_rng(7)
    for frame in open_recording(shared_path(NUSCENES), scans=scans):
        points = frame.points
        cloud = np.zeros(len(points), [("x", "f4"), ("y", "f4"), ("z", "f4"), ("ring", "u2")])
        for n in "xyz":
            cloud[n] = points[n]
        cloud["ring"] = np.arange(len(points)) % 32
        rows, cols = np.nonzero(frame.point_index >= 0)  # the firing order's rows agree
        assert np.array_equal(31 - cloud["ring"][frame.point_index[rows, cols]], rows)
        if variant == "shuffled":
            cloud = cloud[rng.permutation(len(cloud))]
        elif variant == "dropped":
            cloud = cloud[rng.random(len(cloud)) >= 0.1]
        write_pcd(folder / f"{frame.index:02d}.pcd", cloud)


@pytest.mark.parametrize("variant", ["file order", "shuffled", "dropped"])
def test_a_32_beam_velodyne_with_its_rings_keeps_98_percent_of_its_distinct_points(
        tmp_path, variant):
    # nuScenes sweeps are motion-compensated: one laser's points of two moments (and both
    # ends of a turn past 360 deg) share a pixel; the first scans, the car fastest, worst
    _nuscenes_with_rings(tmp_path / "hdl32", variant)
    with warnings.catch_warnings():
        warnings.simplefilter("error", LidarEnhWarning)  # no scan is broken
        rec = open_recording(tmp_path / "hdl32")
        frames = list(rec)
    assert (rec.geometry.H, rec.geometry.W, rec.geometry.rows_from) == (32, 1088, "ring field")
    kept = [kept_percent(frame) for frame in frames]
    first = []
    for frame in frames:
        xyz, returns = cloud_returns(frame.points)
        # the no-returns the compensation moved off the origin (each shared by the lasers of
        # a firing that saw nothing: 12-13 % of the points, ~3 % of the distinct ones), all
        # near it
        assert 5 < 100 * (~returns).mean() < 20
        assert np.linalg.norm(xyz[~returns], axis=1).max() < 1.0
        on = xyz[frame.point_index[frame.point_index >= 0]]
        first.append(100 * len(np.unique(on, axis=0)) / len(np.unique(xyz[returns], axis=0)))
    assert len(kept) == 3 and min(kept) >= 98.0  # before the second layer: 90-92 %
    assert min(first) < 97.0  # the second-return layer is what gets there
