"""Point cloud files (.pcd ascii/binary/binary_compressed, KITTI .bin, .ply) and folders."""

from __future__ import annotations

import struct

import lzf  # liblzf (python-neo-lzf), as PCL compresses
import numpy as np
import pytest

from lidarenh.errors import LidarEnhError, LidarEnhWarning
from lidarenh.io.clouds.files import read_cloud
from lidarenh.io.clouds.folder import open_cloud_folder
from lidarenh.io.clouds.pcd import write_pcd
from lidarenh.sensor.columns import point_columns
from lidarenh.sensor.rings import ELEVATION, FIRING_BY_FIRING, RING_BY_RING, ring_order
from lidarenh.sensor.rows import point_rows
from lidarenh.sensor.tilt import scan_tilt_deg
from tests.conftest import shared_path, tool

CLOUD_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4"),
                        ("t", "<u4"), ("ring", "<u2"), ("normal", "<f4", (3,))])


def realistic_cloud(n=2000, seed=0):
    """A 16-beam scan with the fields lidar drivers write (xyz, intensity, t, ring, normals)."""
    rng = np.random.default_rng(seed)
    ring = rng.integers(0, 16, n)
    azimuth = rng.uniform(-np.pi, np.pi, n)
    elevation = np.deg2rad(-15 + 2 * ring)
    r = rng.uniform(1, 60, n)
    pts = np.empty(n, CLOUD_DTYPE)
    pts["x"] = r * np.cos(elevation) * np.cos(azimuth)
    pts["y"] = r * np.cos(elevation) * np.sin(azimuth)
    pts["z"] = r * np.sin(elevation)
    pts["intensity"] = rng.uniform(0, 255, n).round()
    # ns from scan start of a clockwise 10 Hz sweep (Ouster convention: column m at m/W turns)
    pts["t"] = (1 - np.mod(azimuth, 2 * np.pi) / (2 * np.pi)) * 100_000_000
    pts["ring"] = ring
    pts["normal"] = rng.normal(size=(n, 3))
    pts["x"][:3] = np.nan  # no-return points as PCL writes them
    return pts


def assert_same(a, b):
    assert a.dtype.names == b.dtype.names
    for name in a.dtype.names:
        np.testing.assert_array_equal(a[name], b[name])


# --- PCD -------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["ascii", "binary", "binary_compressed"])
def test_pcd_round_trip_keeps_every_field(tmp_path, kind):
    pts = realistic_cloud()
    back = read_cloud(write_pcd(tmp_path / "scan.pcd", pts, data=kind))
    assert_same(pts, back)


def test_pcd_hand_written_ascii_with_padding_and_organized_header(tmp_path):
    text = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z _ rgb\n"
        "SIZE 4 4 4 1 4\nTYPE F F F U U\nCOUNT 1 1 1 4 1\nWIDTH 2\nHEIGHT 2\n"
        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
        "1 2 3 0 0 0 0 4278190335\n4 5 6 0 0 0 0 255\nnan nan nan 0 0 0 0 0\n7 8 9 0 0 0 0 1\n"
    )
    (tmp_path / "a.pcd").write_text(text)
    pts = read_cloud(tmp_path / "a.pcd")
    assert pts.dtype.names == ("x", "y", "z", "rgb") and len(pts) == 4
    np.testing.assert_array_equal(pts["z"], [3, 6, np.nan, 9])
    assert pts["rgb"][0] == 4278190335 and pts["rgb"].dtype == np.uint32


@pytest.mark.parametrize("count", [1, 3])
def test_pcd_binary_compressed_is_stored_field_by_field(tmp_path, count):
    # written by hand the way PCL does (pcd_io.cpp, writeBinaryCompressed): all x, then all
    # n (a COUNT field: its COUNT values point by point), then all i, LZF-compressed
    x, i = np.arange(5, dtype="<f4"), np.arange(10, 15, dtype="<u2")
    n = np.arange(5 * count, dtype="<f4").reshape(5, count) * -1.5
    raw = x.tobytes() + n.tobytes() + i.tobytes()
    packed = lzf.compress(raw)
    header = (f"VERSION 0.7\nFIELDS x n i\nSIZE 4 4 2\nTYPE F F U\nCOUNT 1 {count} 1\n"
              "WIDTH 5\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 5\nDATA binary_compressed\n")
    path = tmp_path / "c.pcd"
    path.write_bytes(header.encode() + struct.pack("<II", len(packed), len(raw)) + packed)
    pts = read_cloud(path)
    assert pts.dtype.names == ("x", "n", "i")
    np.testing.assert_array_equal(pts["x"], x)
    np.testing.assert_array_equal(pts["n"], n if count > 1 else n[:, 0])
    np.testing.assert_array_equal(pts["i"], i)
    flipped = bytearray(path.read_bytes())
    flipped[len(header) + 8 + 3 : len(header) + 8 + 9] = b"\xff" * 6  # inside the LZF tokens
    path.write_bytes(bytes(flipped))
    with pytest.raises(LidarEnhError, match="c.pcd: expected 5 points of binary_compressed"):
        read_cloud(path)


def test_pcd_truncated_or_corrupt_data_raises(tmp_path):
    pts = realistic_cloud(100)
    for kind, cut in (("binary", 200), ("binary_compressed", 50), ("ascii", 300)):
        blob = write_pcd(tmp_path / "s.pcd", pts, data=kind).read_bytes()
        (tmp_path / "s.pcd").write_bytes(blob[:-cut])
        with pytest.raises(LidarEnhError, match="s.pcd: expected"):
            read_cloud(tmp_path / "s.pcd")
    (tmp_path / "r.pcd").write_bytes(np.random.default_rng(0).bytes(500))
    with pytest.raises(LidarEnhError, match="r.pcd: expected"):
        read_cloud(tmp_path / "r.pcd")


def test_real_pcd_files():
    nuscenes = read_cloud(shared_path("spinning/nuscenes/clouds/0.pcd"))
    assert nuscenes.dtype.names == ("x", "y", "z") and len(nuscenes) == 34688
    kitti = read_cloud(shared_path("spinning/kitti-raw-intensity/clouds/0000000000.pcd"))
    assert kitti.dtype.names == ("x", "y", "z", "intensity") and len(kitti) == 119978
    assert 0 <= kitti["intensity"].min() and kitti["intensity"].max() <= 1


# --- KITTI .bin and PLY ------------------------------------------------------------------------
def test_kitti_bin(tmp_path):
    table = np.random.default_rng(0).normal(size=(300, 4)).astype("<f4")
    table.tofile(tmp_path / "000000.bin")
    pts = read_cloud(tmp_path / "000000.bin")
    assert pts.dtype.names == ("x", "y", "z", "intensity")
    np.testing.assert_array_equal(pts["intensity"], table[:, 3])
    (tmp_path / "bad.bin").write_bytes(table.tobytes()[:-3])
    with pytest.raises(LidarEnhError, match="multiple of 16"):
        read_cloud(tmp_path / "bad.bin")


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_vertices_in_every_format(tmp_path, fmt):
    rng = np.random.default_rng(1)
    n = 50
    order = ">" if fmt == "binary_big_endian" else "<"
    pts = np.empty(n, [("x", order + "f4"), ("y", order + "f4"), ("z", order + "f4"),
                       ("intensity", order + "u2"), ("ring", "u1")])
    for name in ("x", "y", "z"):
        pts[name] = rng.normal(size=n)
    pts["intensity"], pts["ring"] = rng.integers(0, 4000, n), rng.integers(0, 32, n)
    header = (f"ply\nformat {fmt} 1.0\ncomment written by a test\nelement vertex {n}\n"
              "property float x\nproperty float y\nproperty float z\n"
              "property ushort intensity\nproperty uchar ring\n"
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n")
    if fmt == "ascii":
        body = "".join(f"{x!r} {y!r} {z!r} {i} {r}\n" for x, y, z, i, r in pts.tolist())
        body += "3 0 1 2\n"
        blob = header.encode() + body.encode()
    else:
        face = b"\x03" + np.array([0, 1, 2], order + "i4").tobytes()
        blob = header.encode() + pts.tobytes() + face
    (tmp_path / "s.ply").write_bytes(blob)
    back = read_cloud(tmp_path / "s.ply")
    assert back.dtype.names == pts.dtype.names
    for name in pts.dtype.names:
        np.testing.assert_array_equal(back[name], pts[name])
    (tmp_path / "t.ply").write_bytes(blob[: len(header) + 40])
    with pytest.raises(LidarEnhError, match="t.ply: expected"):
        read_cloud(tmp_path / "t.ply")


# --- folders -----------------------------------------------------------------------------------
def scan_folder(tmp_path, count=12, poses=True):
    """A folder of `count` scans 0.pcd ... with point counts 1000 + i, and poses/i.txt."""
    folder = tmp_path / "run"
    (folder / "clouds").mkdir(parents=True)
    for i in range(count):
        write_pcd(folder / "clouds" / f"{i}.pcd", realistic_cloud(1000 + i, seed=i))
    if poses:
        (folder / "poses").mkdir()
        for i in range(count):
            (folder / "poses" / f"{i}.txt").write_text(f"1 0 0 {i} 0 1 0 0 0 0 1 0\n")
    return folder


def test_folder_is_read_in_natural_order_with_its_poses(tmp_path):
    rec = open_cloud_folder(scan_folder(tmp_path))
    assert len(rec) == 12
    assert [len(rec[i].points) for i in (2, 10, 11)] == [1002, 1010, 1011]
    np.testing.assert_array_equal(rec.ground_truth.positions[:, 0], np.arange(12))
    np.testing.assert_array_equal(rec.ground_truth.stamps_ns, np.arange(12) * 100_000_000)
    frame = rec[10].validate()
    assert frame.geometry.H == 16  # rings 0..15 of the cloud's ring field
    assert frame.channels_present() == ["range", "signal"]
    valid = frame.point_index >= 0
    np.testing.assert_array_equal(frame.signal[valid],
                                  frame.points["intensity"][frame.point_index[valid]])
    # column times come from the t field: column c of W at c / W of the 0.1 s turn
    w = frame.geometry.W
    assert frame.timestamps.shape == (w,)
    np.testing.assert_allclose(frame.timestamps[8:-8], np.arange(w)[8:-8] / w * 0.1, atol=0.002)


def test_folder_stamps_from_kitti_timestamps_and_file_names(tmp_path):
    folder = scan_folder(tmp_path, count=3, poses=False)
    (folder / "timestamps.txt").write_text(
        "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.074864145\n"
        "2011-09-26 13:02:26.185419624\n")
    rec = open_cloud_folder(folder)
    assert rec.stamps_ns[0] == 1317042145_964389445
    assert rec[1].stamp_ns - rec[0].stamp_ns == 110_474_700
    named = tmp_path / "named"
    named.mkdir()
    for stamp in ("1565340816.911679", "1565340817.011679"):
        write_pcd(named / f"{stamp}.pcd", realistic_cloud(500))
    assert open_cloud_folder(named).stamps_ns[1] == 1565340817_011679000


def test_folder_stamps_from_absolute_point_times(tmp_path):
    folder = tmp_path / "hesai"
    folder.mkdir()
    expected = []
    for i in range(3):
        pts = realistic_cloud(800, seed=i)
        stamped = np.empty(len(pts), pts.dtype.descr + [("timestamp", "<f8")])
        for name in pts.dtype.names:
            stamped[name] = pts[name]
        stamped["timestamp"] = 1690000000.25 + 0.1 * i + pts["t"] * 1e-9
        write_pcd(folder / f"{i}.pcd", stamped)
        expected.append(100_000_000 * i + int(pts["t"].min()))
    rec = open_cloud_folder(folder)
    assert rec.stamps_source.startswith("from the earliest per-point time")
    # float64 seconds since the epoch hold about 0.2 us
    np.testing.assert_allclose(rec.stamps_ns - 1690000000_250000000, expected, atol=1000)


def test_folder_with_a_tum_side_file_is_matched_by_stamp(tmp_path):
    folder = scan_folder(tmp_path, count=3, poses=False)
    lines = [f"{0.1 * i + 0.02:.3f} {i} 0 0 0 0 0 1" for i in range(-1, 5)]
    (folder / "groundtruth.txt").write_text("# t x y z qx qy qz qw\n" + "\n".join(lines) + "\n")
    rec = open_cloud_folder(folder)
    np.testing.assert_allclose(rec.ground_truth.at(rec.stamps_ns)[:, 0, 3], [-0.2, 0.8, 1.8])


def test_folder_errors_are_one_sentence(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(LidarEnhError, match="empty: expected point cloud files.*empty folder"):
        open_cloud_folder(empty)
    folder = scan_folder(tmp_path, count=4)
    (folder / "poses" / "3.txt").unlink()
    with pytest.raises(LidarEnhError, match=r"one pose per scan \(4 scans\), found 3 poses"):
        open_cloud_folder(folder)
    (folder / "clouds" / "2.pcd").write_bytes(b"\x00\x01garbage" * 30)
    # a corrupt scan is left out with one warning naming it, the others read
    with pytest.warns(LidarEnhWarning, match="2.pcd: scan skipped .*PCD header") as seen:
        rec = open_cloud_folder(folder, poses=False, fit_scans=1)
    assert len(seen) == 1 and rec.ground_truth is None
    assert len(rec) == 3 and [f.name for f, _ in rec.skipped] == ["2.pcd"]
    assert "1 unreadable scan(s): 2.pcd" in rec.describe()["skipped"]
    with pytest.raises(LidarEnhError, match="no such path"):
        open_cloud_folder(tmp_path / "nothing")


# --- real unorganized scans -------------------------------------------------------------------
def cloud_rows(frame):
    """(N,) row of every point of the frame's cloud, found again from the cloud alone."""
    xyz = np.stack([frame.points[n] for n in "xyz"], axis=-1).astype(np.float64)
    valid = np.isfinite(xyz).all(axis=1) & (np.abs(xyz).sum(axis=1) > 0)
    return point_rows(frame.geometry, xyz, valid)


def assert_exact_round_trip(frame):
    """Each kept pixel's point projects back to that pixel with the frame's geometry and the
    rows found again from the cloud (ring field, firing order or levelled elevations); the
    columns of a cloud kept firing by firing are its firings, found again from the cloud."""
    rows, cols = np.nonzero(frame.point_index >= 0)
    index = frame.point_index[rows, cols]
    assert len(np.unique(index)) == len(index)  # no point on two pixels
    xyz = np.stack([frame.points[n][index] for n in "xyz"], axis=-1).astype(np.float64)
    found = cloud_rows(frame)
    r, c, rng = frame.geometry.project(xyz, rows=None if found is None else found[index])
    np.testing.assert_array_equal(r, rows)
    cloud = np.stack([frame.points[n] for n in "xyz"], axis=-1).astype(np.float64)
    returns = np.isfinite(cloud).all(axis=1) & (np.abs(cloud).sum(axis=1) > 0)
    firing_col = point_columns(frame.geometry, cloud, returns)
    if firing_col is not None:
        c = firing_col[index]
    # a column exactly half way between two (in float64; the frame's columns are rounded in
    # float32) may go either way: 1 point in 22 k of Hilti's scans 0 and 29
    tie = np.abs(np.abs(c - np.floor(c)) - 0.5) < 1e-3
    again = np.rint(c).astype(np.int64) % frame.geometry.W
    np.testing.assert_array_equal(again[~tie], cols[~tie])
    assert np.all(np.abs((again[tie] - cols[tie] + 1) % frame.geometry.W - 1) <= 1)
    np.testing.assert_array_equal(frame.xyz[rows, cols], xyz.astype(np.float32))
    np.testing.assert_allclose(frame.range[rows, cols], rng, rtol=1e-6)


# HDL-32E at 20 Hz fires 1084 times a turn, Hesai XT32 at 10 Hz 2000 times: the smallest
# multiple of 64 that gives every firing its own column.
@pytest.mark.parametrize("name, scans, beams, columns",
                         [("nuscenes", 39, 32, 1088), ("hilti", 30, 32, 2048)])
def test_real_spinning_folders_round_trip(name, scans, beams, columns):
    rec = open_cloud_folder(shared_path(f"spinning/{name}"))
    assert len(rec) == scans and len(rec.ground_truth) == scans
    assert rec.geometry.H == beams and rec.geometry.W == columns
    for i in (0, scans - 1):
        frame = rec[i].validate()
        assert_exact_round_trip(frame)
        # most points have a pixel of their own (few collisions)
        assert (frame.point_index >= 0).sum() > 0.75 * len(frame.points)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["nuscenes", "hilti"])
def test_real_spinning_folders_every_scan_round_trips(name):
    rec = open_cloud_folder(shared_path(f"spinning/{name}"))
    for frame in rec:
        assert_exact_round_trip(frame.validate())


def test_nuscenes_beams_are_the_hdl32e_comb():
    rec = open_cloud_folder(shared_path("spinning/nuscenes"))
    # HDL-32E: 32 beams from +10.67 to -30.67 deg, 1.33 deg apart
    np.testing.assert_allclose(rec.geometry.beam_altitude_deg, np.linspace(10.67, -30.67, 32),
                               atol=0.15)


def test_kitti_raw_gives_range_and_signal_from_intensity():
    rec = open_cloud_folder(shared_path("spinning/kitti-raw-intensity"))
    assert len(rec) == 22 and rec.ground_truth is None and rec.geometry.H == 64
    frame = rec[5].validate()
    assert frame.channels_present() == ["range", "signal"]
    valid = frame.valid
    np.testing.assert_array_equal(frame.signal[valid],
                                  frame.points["intensity"][frame.point_index[valid]])
    assert frame.signal[valid].std() > 0.05
    assert np.percentile(frame.range[valid], 90) > 15


# --- ring recovery on the real recordings (issue 11) -------------------------------------------
def kept_share(frame, distinct: bool = False) -> float:
    """Share of the frame's valid points (or of the distinct ones) on a pixel of their own."""
    xyz = np.stack([frame.points[n] for n in "xyz"], axis=-1)
    valid = np.isfinite(xyz).all(axis=1) & (np.abs(xyz).sum(axis=1) > 0)
    count = len(np.unique(xyz[valid], axis=0)) if distinct else valid.sum()
    return (frame.point_index >= 0).sum() / count


def row_medians(frame, levelled: bool = False) -> np.ndarray:
    """Median elevation (deg) of each row's points farther than 5 m (rows with >= 20 such)."""
    hit = (frame.point_index >= 0) & (frame.range > 5.0)
    rows = np.nonzero(hit)[0]
    p = frame.xyz[hit].astype(np.float64)
    elevation = np.degrees(np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1])))
    if levelled:
        xyz = np.stack([frame.points[n] for n in "xyz"], axis=-1).astype(np.float64)
        valid = np.isfinite(xyz).all(axis=1) & (np.abs(xyz).sum(axis=1) > 0)
        tilt = scan_tilt_deg(frame.geometry.beam_altitude_deg, xyz, valid)
        elevation = elevation - tilt[frame.point_index[hit]]
    return np.array([np.median(elevation[rows == r]) for r in range(frame.geometry.H)
                     if (rows == r).sum() >= 20])


def assert_one_ring_per_row(medians):
    """Row medians in strict order, top first, no gap under half the median gap."""
    gaps = -np.diff(medians)
    assert np.all(gaps > 0)
    assert gaps.min() >= 0.5 * np.median(gaps)


@pytest.fixture(scope="module")
def balm():
    return open_cloud_folder(shared_path("real/balm-os0-64-70scans"))


def test_balm_has_64_elevation_rings_at_2048_columns_and_2_hz(balm):
    g = balm.geometry
    assert (g.H, g.W, g.rows_from) == (64, 2048, ELEVATION)
    assert g.frequency_hz == 2.0  # keyframes 0.5 s apart, from the file-name stamps
    # 64 rings over ~90 deg, about 1.4 deg apart
    assert 88 < np.ptp(g.beam_altitude_deg) < 92
    assert 1.3 < np.median(-np.diff(g.beam_altitude_deg)) < 1.5


@pytest.mark.parametrize("scan", [0, 36, 58])  # still; turning hand-held (worst before fix)
def test_balm_scans_keep_their_points_exactly(balm, scan):
    frame = balm[scan].validate()
    assert kept_share(frame) >= 0.95
    assert_exact_round_trip(frame)
    # the levelled rows stay one ring each, in order
    assert np.all(np.diff(row_medians(frame, levelled=True)) < 0)


def test_balm_still_scan_rows_are_one_ring_each(balm):
    frame = balm[0]
    assert kept_share(frame) >= 0.97
    assert_one_ring_per_row(row_medians(frame))


def one_ring_per_row(medians) -> bool:
    """Row medians in strict order, top first, no gap under half the median gap."""
    gaps = -np.diff(medians)
    return bool(np.all(gaps > 0) and gaps.min() >= 0.5 * np.median(gaps))


def ring_jumps(frame) -> float:
    """Share of a row's neighbouring far pixels (> 5 m) whose plain elevations differ by over
    half a ring gap: where a row switches from one ring to the next along the azimuth (a
    tilted ring's elevation changes by ~0.02 gap from one column to the next)."""
    gap = float(np.median(-np.diff(frame.geometry.beam_altitude_deg)))
    xyz = frame.xyz.astype(np.float64)
    elevation = np.degrees(np.arctan2(xyz[..., 2], np.hypot(xyz[..., 0], xyz[..., 1])))
    far = frame.range > 5
    pair = far[:, 1:] & far[:, :-1]
    return float(np.mean(np.abs(np.diff(elevation, axis=1))[pair] > 0.5 * gap))


def test_balm_every_scan_keeps_95_percent_median_97(balm):
    steps_off = tool("projection_quality").ring_steps_off
    shares, levelled, plain, jumps, off = [], [], [], [], []
    for frame in balm:
        shares.append(kept_share(frame))
        levelled.append(one_ring_per_row(row_medians(frame, levelled=True)))
        plain.append(one_ring_per_row(row_medians(frame)))
        jumps.append(ring_jumps(frame))
        off.append(steps_off(frame))
    assert min(shares) >= 0.97 and np.median(shares) >= 0.99
    # rows follow one ring round the turn: no row switches rings between far neighbours on
    # the median scan, and vertical neighbours are one ring apart on every scan (before the
    # ring search, 16 turning scans had over 1 % of their pairs 0 or 2 rings apart, 11.5 %
    # at worst: a fit from the nearest rings kept the next ring where the turn moved the
    # rings by over half a gap)
    assert np.median(jumps) < 2e-4 and max(jumps) < 0.012
    assert np.median(off) < 0.01 and max(off) < 1.0
    # one ring a row, in order, on every scan from the levelled elevations (the sensor's own
    # frame). From the plain ones it holds on 64 of 70: on scans taken while the hand-held
    # sensor turns, a ring's plain elevation swings by up to ~1.5 ring gaps around the turn,
    # so its median follows where the row has far points, and two rows' medians can meet
    # although each row is one ring (the steps above)
    assert all(levelled) and sum(plain) >= 63


def test_balm_info_says_2_hz_rows_and_points_kept(balm, capsys):
    from lidarenh.cli.info import summary

    lines = dict(summary(balm, balm.describe()))
    assert "2 Hz" in lines["image"] and lines["scan rate"] == "2 Hz (from the scan stamps)"
    assert lines["stamps"] == "from the file names"
    assert lines["rows from"] == ELEVATION
    assert "% of the valid points" in lines["points kept"]


def test_kitti_raw_rows_are_its_64_lasers_in_firing_order():
    rec = open_cloud_folder(shared_path("spinning/kitti-raw-intensity"))
    g = rec.geometry
    # 2176 columns: the HDL-64E fires ~2140 times a turn (every 7th firing half a step after
    # the last), successive points of a laser on successive columns: 99.6 % kept (was 92.7 %
    # at 2048 columns by the median step and rounding alone)
    assert (g.H, g.W, g.rows_from) == (64, 2176, RING_BY_RING)
    for scan in (0, 21):
        frame = rec[scan].validate()
        assert kept_share(frame) >= 0.99
        assert_exact_round_trip(frame)
        # row k holds the k-th laser of the file: pieces between azimuth returns to the start
        order = ring_order(np.stack([frame.points[n] for n in "xyz"], axis=-1))
        assert order.method == RING_BY_RING and order.count == 64
        assert np.all(np.diff(order.rows[order.rows >= 0]) >= 0)  # rows climb through the file
        assert_one_ring_per_row(order.altitude_deg)


def test_nuscenes_rows_are_its_32_lasers_firing_by_firing():
    rec = open_cloud_folder(shared_path("spinning/nuscenes"))
    g = rec.geometry
    assert (g.H, g.rows_from) == (32, FIRING_BY_FIRING)
    frame = rec[10].validate()
    # point i is laser i % 32, elevations climbing through the firing: row 31 - i % 32
    rows = cloud_rows(frame)
    np.testing.assert_array_equal(rows, 31 - np.arange(len(rows)) % 32)
    # columns are firings: the points of a firing share a column, the next firing the next
    # one, so the ~10 % exact copies of another laser's point in a firing keep pixels too
    _, cols = np.nonzero(frame.point_index >= 0)
    firing = frame.point_index[frame.point_index >= 0] // 32
    assert len(np.unique(np.stack([firing, cols]), axis=1)[0]) == len(np.unique(firing))
    assert kept_share(frame) >= 0.90


@pytest.mark.slow
def test_nuscenes_keeps_90_percent_of_all_points_on_every_scan():
    shares = [kept_share(frame) for frame in open_cloud_folder(shared_path("spinning/nuscenes"))]
    assert len(shares) == 39 and min(shares) >= 0.90


def test_hilti_rows_are_its_32_rings():
    rec = open_cloud_folder(shared_path("spinning/hilti"))
    assert (rec.geometry.H, rec.geometry.rows_from) == (32, ELEVATION)
    frame = rec[29].validate()  # a moving scan: every ring sees something
    assert_one_ring_per_row(row_medians(frame))
    assert kept_share(frame) >= 0.99


def test_a_cloud_without_rings_is_one_sentence_and_exit_2(tmp_path, capsys):
    from lidarenh.cli import main

    rng = np.random.default_rng(0)
    folder = tmp_path / "scattered"
    folder.mkdir()
    for i in range(3):
        pts = np.zeros(20000, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
        v = rng.normal(size=(20000, 3))
        v *= rng.uniform(1, 30, (20000, 1)) / np.linalg.norm(v, axis=1, keepdims=True)
        pts["x"], pts["y"], pts["z"] = v.T
        write_pcd(folder / f"{i}.pcd", rng.permutation(pts))
    with pytest.raises(LidarEnhError, match="expected rings"):
        open_cloud_folder(folder)
    assert main(["info", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert "scattered: expected rings" in err and len(err.splitlines()) == 1
