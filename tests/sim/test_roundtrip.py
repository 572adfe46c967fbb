"""simulate -> bag -> open_recording gives back the simulator's own scans and ground truth."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from lidarenh.cli import main
from lidarenh.errors import LidarEnhError
from lidarenh.io.sources import open_recording
from lidarenh.io.trajectory import read_trajectory
from lidarenh.sim import simulate_sequence
from lidarenh.sim.sequence import tum_path
from lidarenh.sim.stream import simulate_scans

SCANS = 2


@pytest.fixture(scope="module")
def truth():
    """The simulator's own scans of the sequence both layouts write."""
    return list(simulate_scans("lab-hard", SCANS, seed=3))


@pytest.mark.parametrize("layout, name", [("ouster-ros", "seq"), ("tiers", "seq.bag")])
def test_round_trip_gives_back_the_simulated_scans(tmp_path, truth, layout, name):
    out = simulate_sequence("lab-hard", SCANS, out=tmp_path / name, layout=layout, seed=3)
    rec = open_recording(out)
    assert len(rec) == SCANS
    assert rec.describe()["layout"] == layout
    assert rec.geometry.pixel_shift_by_row.tolist() == truth[0][2].pixel_shift_by_row.tolist()
    for i, (stamp, scan, _) in enumerate(truth):
        frame = rec[i]
        assert frame.stamp_ns == stamp
        assert frame.channels_present() == ["range", "signal", "near_ir", "reflectivity"]
        valid = scan.range_mm > 0
        assert 0.5 < valid.mean() < 1.0  # mostly returns, some dropouts
        np.testing.assert_array_equal(frame.valid, valid)
        # float32 metres from integer millimetres: equal to float32 precision
        np.testing.assert_allclose(frame.range, scan.range, rtol=1e-6, atol=0)
        np.testing.assert_array_equal(frame.xyz, scan.xyz)
        np.testing.assert_array_equal(frame.signal, scan.signal)
        np.testing.assert_array_equal(frame.reflectivity, scan.reflectivity.astype(np.float32))
        np.testing.assert_array_equal(frame.near_ir, scan.near_ir.astype(np.float32))
        np.testing.assert_allclose(frame.timestamps, scan.column_time_ns * 1e-9, atol=1e-9)
        # pixels map back to cloud points of the same range (mm)
        picked = frame.points.reshape(-1)[frame.point_index[valid]]
        np.testing.assert_array_equal(picked["range"], scan.range_mm[valid])
    gt = rec.ground_truth
    poses = np.array([s.pose for _, s, _ in truth])
    np.testing.assert_array_equal(gt.stamps_ns, [t for t, _, _ in truth])
    np.testing.assert_allclose(gt.poses, poses, atol=1e-9)
    tum = read_trajectory(tum_path(out))
    np.testing.assert_array_equal(tum.stamps_ns, gt.stamps_ns)
    np.testing.assert_allclose(tum.poses, poses, atol=1e-9)
    assert not list(tmp_path.glob(".*partial*"))  # no staging left behind


def _digest(path: Path) -> dict[str, str]:
    files = sorted(p for p in ([path] if path.is_file() else path.rglob("*")) if p.is_file())
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


@pytest.mark.parametrize("layout, name", [("ouster-ros", "seq"), ("tiers", "seq.bag")])
def test_same_seed_same_bytes(tmp_path, layout, name):
    first = simulate_sequence("corridor", 1, out=tmp_path / "a" / name, layout=layout, seed=5)
    again = simulate_sequence("corridor", 1, out=tmp_path / "b" / name, layout=layout, seed=5)
    other = simulate_sequence("corridor", 1, out=tmp_path / "c" / name, layout=layout, seed=6)
    assert _digest(first) == _digest(again)
    assert _digest(tum_path(first)) == _digest(tum_path(again))
    assert _digest(first) != _digest(other)


def test_overwrite_replaces_and_refuses_without_flag(tmp_path):
    out = simulate_sequence("hall", 1, out=tmp_path / "h", seed=0)
    with pytest.raises(LidarEnhError, match="existing"):
        simulate_sequence("hall", 1, out=out, seed=0)
    simulate_sequence("hall", 1, out=out, seed=1, overwrite=True)
    assert len(open_recording(out)) == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scene", "moon", "--scans", "2"], "unknown scene 'moon'"),
        (["--scene", "hall", "--scans", "0"], "positive number of scans"),
        (["--scene", "hall", "--scans", "-3"], "positive number of scans"),
        (["--scene", "hall", "--scans", "2", "--sensor", "os7-99"], "unknown sensor model"),
        (["--scene", "hall", "--scans", "2", "--layout", "tiers"], "expected a .bag file"),
        (["--scene", "hall", "--scans", "2", "--columns", "999"], "columns in"),
        (["--scene", "hall", "--scans", "2", "--near-field-m", "-1"], "a range >= 0 m"),
        (["--scene", "hall", "--scans", "2", "--near-field-m", "nan"], "a range >= 0 m"),
    ],
)
def test_bad_arguments_exit_2_with_one_sentence(tmp_path, capsys, argv, message):
    code = main(["simulate", *argv, "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not any(tmp_path.iterdir())


def test_existing_output_exits_2(tmp_path, capsys):
    (tmp_path / "x.bag").write_bytes(b"keep me")
    argv = ["simulate", "--scene", "hall", "--scans", "1", "--layout", "tiers"]
    code = main([*argv, "--out", str(tmp_path / "x.bag")])
    assert code == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (tmp_path / "x.bag").read_bytes() == b"keep me"


@pytest.mark.parametrize("sensor, columns, hz", [("os1-64", 512, 20.0), ("os2-32", 2048, 10.0)])
def test_other_sensors_and_modes(tmp_path, sensor, columns, hz):
    out = simulate_sequence(
        "road", 2, sensor=sensor, columns=columns, frequency_hz=hz, out=tmp_path / "s"
    )
    rec = open_recording(out)
    beams = int(sensor.split("-")[1])
    assert (rec.geometry.H, rec.geometry.W, rec.geometry.frequency_hz) == (beams, columns, hz)
    first, second = rec[0], rec[1]
    assert second.stamp_ns - first.stamp_ns == round(1e9 / hz)
    np.testing.assert_allclose(np.diff(first.timestamps), 1.0 / (columns * hz), atol=2e-9)
    rated = {"os1": 120.0, "os2": 240.0}[sensor[:3]]
    assert 50.0 < first.range.max() <= rated + 0.2  # beyond an OS0's range, within its own


def test_worker_processes_give_the_same_bytes(tmp_path):
    kwargs = dict(columns=512, seed=2, layout="tiers")
    one = simulate_sequence("lab-easy", 8, out=tmp_path / "a" / "s.bag", workers=1, **kwargs)
    two = simulate_sequence("lab-easy", 8, out=tmp_path / "b" / "s.bag", workers=2, **kwargs)
    assert _digest(one) == _digest(two)


def test_cli_writes_a_readable_sequence(tmp_path, capsys):
    out = tmp_path / "lab.bag"  # a .bag name picks the ROS1 tiers layout
    argv = ["simulate", "--scene", "lab-easy", "--scans", "2"]
    assert main([*argv, "--out", str(out), "--seed", "4", "--columns", "512"]) == 0
    assert "wrote" in capsys.readouterr().out
    rec = open_recording(out)
    assert len(rec) == 2 and rec.geometry.W == 512 and len(rec.ground_truth) == 2
    assert rec.describe()["layout"] == "tiers"
    assert tum_path(out).is_file()


def test_interrupted_run_leaves_nothing(tmp_path):
    def stop(done, total):
        if done == 2:
            raise KeyboardInterrupt

    out = tmp_path / "seq"
    with pytest.raises(KeyboardInterrupt):
        simulate_sequence("lab-easy", 8, out=out, columns=512, workers=2, progress=stop)
    assert list(tmp_path.iterdir()) == []
