"""Cloud files written by other implementations (pypcd4 + liblzf for PCD, plyfile and numpy for
PLY with list properties), read by lidarenh.io.clouds; the project's own compressed PCDs read
by pypcd4; where lidarenh departs from pypcd4, and why."""

from __future__ import annotations

import struct

import lzf  # liblzf's own C code (python-neo-lzf, pulled in by pypcd4)
import numpy as np
import pytest
from plyfile import PlyData, PlyElement
from pypcd4 import Encoding, PointCloud

from lidarenh.errors import LidarEnhError
from lidarenh.io.clouds.pcd import read_pcd, write_pcd
from lidarenh.io.clouds.ply import read_ply
from tests.data.conftest import SyntheticRecording

FIELDS = ("x", "y", "z", "intensity", "reflectivity", "ring", "t")
TYPES = (np.float32, np.float32, np.float32, np.float32, np.uint16, np.uint8, np.float64)


def lidar_points(tmp_path) -> dict[str, np.ndarray]:
    """One synthetic OS1-32 scan (512 columns) as an ouster-ros cloud would carry it, no-return
    pixels kept as zeros (long runs LZF back-references cover), row-major: 16,384 points."""
    frame = SyntheticRecording(tmp_path / "scan.bag", n=1, model="os1-32", columns=512)[0]
    h, w = frame.shape
    xyz = frame.xyz.reshape(-1, 3)
    return {
        "x": xyz[:, 0].astype(np.float32), "y": xyz[:, 1].astype(np.float32),
        "z": xyz[:, 2].astype(np.float32), "intensity": frame.signal.reshape(-1),
        "reflectivity": frame.reflectivity.reshape(-1).astype(np.uint16),
        "ring": np.repeat(np.arange(h, dtype=np.uint8), w),
        "t": np.tile(frame.timestamps, h).astype(np.float64),
    }


@pytest.mark.parametrize("encoding", [Encoding.BINARY_COMPRESSED, Encoding.BINARY,
                                      Encoding.ASCII])
def test_pcd_written_by_pypcd4_reads_field_for_field(tmp_path, encoding):
    points = lidar_points(tmp_path)
    path = tmp_path / "scan.pcd"
    cloud = PointCloud.from_points([points[f] for f in FIELDS], FIELDS, TYPES)
    cloud.save(path, encoding=encoding)
    assert f"DATA {encoding.value}".encode() in path.read_bytes()[:400]
    back = read_pcd(path)
    assert back.dtype.names == FIELDS and len(back) == 16_384
    for name, dtype in zip(FIELDS, TYPES, strict=True):
        assert back[name].dtype == dtype
        if encoding == Encoding.ASCII and dtype != np.uint8 and dtype != np.uint16:
            np.testing.assert_allclose(back[name], points[name], rtol=1e-6)  # printed digits
        else:
            np.testing.assert_array_equal(back[name], points[name])


def test_compressed_pcd_of_ours_reads_in_pypcd4(tmp_path):
    points = lidar_points(tmp_path)
    table = np.empty(len(points["x"]), [(f, t) for f, t in zip(FIELDS, TYPES, strict=True)])
    for name in FIELDS:
        table[name] = points[name]
    path = write_pcd(tmp_path / "ours.pcd", table, data="binary_compressed")
    theirs = PointCloud.from_path(path)
    assert tuple(theirs.fields) == FIELDS
    decoded = theirs.numpy()  # (N, fields) float64
    for i, name in enumerate(FIELDS):
        np.testing.assert_array_equal(decoded[:, i], table[name].astype(np.float64))


def test_compressed_count_fields_are_read_as_pcl_lays_them_out_not_as_pypcd4(tmp_path):
    """PCL stores a COUNT > 1 field of a binary_compressed file point by point (pcd_io.cpp,
    writeBinaryCompressed); pypcd4 1.5 reads COUNT blocks of one value each, scrambling it,
    so lidarenh.io.clouds.pcd decodes such files itself (with liblzf). The day pypcd4 reads
    them right, the assert on its values fails and the workaround can go."""
    normal = np.arange(12, dtype="<f4").reshape(4, 3)
    x = np.arange(4, dtype="<f4")
    raw = x.tobytes() + normal.tobytes()
    packed = lzf.compress(raw)
    header = ("VERSION 0.7\nFIELDS x normal\nSIZE 4 4\nTYPE F F\nCOUNT 1 3\nWIDTH 4\n"
              "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary_compressed\n")
    path = tmp_path / "pcl.pcd"
    path.write_bytes(header.encode() + struct.pack("<II", len(packed), len(raw)) + packed)
    np.testing.assert_array_equal(read_pcd(path)["normal"], normal)
    theirs = PointCloud.from_path(path).numpy()[:, 1:]  # (4, 3): normal__0000 ... 0002
    assert not np.array_equal(theirs, normal)
    np.testing.assert_array_equal(theirs, normal.reshape(3, 4).T)  # column blocks


# --- PLY with list properties --------------------------------------------------------------
def mesh_tables(n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (x, y, z float, intensity ushort, a `neighbours` list of 0-4 ints between them,
    ring uchar) and 7 faces (`vertex_indices` lists of 3 or 4 ints)."""
    rng = np.random.default_rng(5)
    vertex = np.empty(n, [("x", "f4"), ("y", "f4"), ("z", "f4"), ("intensity", "u2"),
                          ("neighbours", "O"), ("ring", "u1")])
    for name in ("x", "y", "z"):
        vertex[name] = rng.normal(0, 5, n)
    vertex["intensity"], vertex["ring"] = rng.integers(0, 4000, n), rng.integers(0, 32, n)
    vertex["neighbours"] = [rng.integers(0, n, i % 5).astype("i4") for i in range(n)]
    faces = np.empty(7, [("vertex_indices", "O")])
    faces["vertex_indices"] = [rng.integers(0, n, 3 + i % 2).astype("i4") for i in range(7)]
    return vertex, faces


def plyfile_mesh(path, text: bool, faces_first: bool) -> np.ndarray:
    """The mesh written by plyfile (ascii or binary little-endian); returns the vertex table.
    (plyfile 1.1 writes rows holding lists in native byte order whatever the header says, so
    its big-endian files are not used: see big_endian_mesh.)"""
    vertex, faces = mesh_tables()
    lists = {"len_types": {"neighbours": "u1", "vertex_indices": "u1"},
             "val_types": {"neighbours": "i4", "vertex_indices": "i4"}}
    elements = [PlyElement.describe(vertex, "vertex", **lists),
                PlyElement.describe(faces, "face", **lists)]
    if faces_first:
        elements.reverse()
    PlyData(elements, text=text, byte_order="<").write(str(path))
    assert np.array_equal(PlyData.read(str(path))["vertex"]["x"], vertex["x"])  # plyfile agrees
    return vertex


def big_endian_mesh(path, faces_first: bool) -> np.ndarray:
    """The same mesh as binary_big_endian, packed row by row with numpy '>' types."""
    vertex, faces = mesh_tables()
    rows = [b"".join([np.array([v["x"], v["y"], v["z"]], ">f4").tobytes(),
                      np.array(v["intensity"], ">u2").tobytes(),
                      bytes([len(v["neighbours"])]), v["neighbours"].astype(">i4").tobytes(),
                      bytes([v["ring"]])]) for v in vertex]
    face_rows = [bytes([len(f)]) + f.astype(">i4").tobytes() for f in faces["vertex_indices"]]
    vertex_header = (f"element vertex {len(vertex)}\nproperty float x\nproperty float y\n"
                     "property float z\nproperty ushort intensity\n"
                     "property list uchar int neighbours\nproperty uchar ring\n")
    face_header = f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
    parts = [(face_header, face_rows), (vertex_header, rows)]
    if not faces_first:
        parts.reverse()
    header = "ply\nformat binary_big_endian 1.0\n" + "".join(h for h, _ in parts)
    body = b"".join(b"".join(r) for _, r in parts)
    path.write_bytes((header + "end_header\n").encode() + body)
    return vertex


def write_mesh(path, fmt: str, faces_first: bool) -> np.ndarray:
    if fmt == "binary_big_endian":
        return big_endian_mesh(path, faces_first)
    return plyfile_mesh(path, fmt == "ascii", faces_first)


FORMATS = ["ascii", "binary_little_endian", "binary_big_endian"]


@pytest.mark.parametrize("faces_first", [False, True], ids=["faces after", "faces first"])
@pytest.mark.parametrize("fmt", FORMATS)
def test_ply_with_list_properties_reads_the_vertices(tmp_path, fmt, faces_first):
    path = tmp_path / "mesh.ply"
    vertex = write_mesh(path, fmt, faces_first)
    assert f"format {fmt}".encode() in path.read_bytes()[:100]
    back = read_ply(path)
    assert back.dtype.names == ("x", "y", "z", "intensity", "ring")  # lists stepped over
    for name in back.dtype.names:
        np.testing.assert_array_equal(back[name], vertex[name])


@pytest.mark.parametrize("faces_first", [False, True], ids=["faces after", "faces first"])
def test_ply_cut_inside_a_list_is_one_sentence(tmp_path, faces_first):
    path = tmp_path / "mesh.ply"
    plyfile_mesh(path, False, faces_first)
    blob = path.read_bytes()
    header = blob.index(b"end_header\n") + len(b"end_header\n")
    for cut in (header + 3, header + 60, len(blob) - (60 if faces_first else 200)):
        (tmp_path / "cut.ply").write_bytes(blob[:cut])
        with pytest.raises(LidarEnhError, match="cut.ply: expected") as err:
            read_ply(tmp_path / "cut.ply")
        assert "\n" not in str(err.value)
