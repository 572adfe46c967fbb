"""PointCloud2 field parser: random field layouts packed byte by byte, parsed back by name."""

from __future__ import annotations

import struct
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lidarenh.errors import LidarEnhError
from lidarenh.io.bags.pointcloud2 import cloud_to_array, fields_dtype

# datatype code -> struct format character, size in bytes
STRUCT = {1: "b", 2: "B", 3: "h", 4: "H", 5: "i", 6: "I", 7: "f", 8: "d"}


@st.composite
def layouts(draw):
    """A random PointCloud2 layout: fields in any order with gaps, point_step >= end."""
    n = draw(st.integers(1, 6))
    names = draw(
        st.lists(
            st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=8),
            min_size=n, max_size=n, unique=True,
        )
    )
    fields, offset = [], 0
    for name in names:
        datatype = draw(st.integers(1, 8))
        count = draw(st.integers(1, 3))
        offset += draw(st.integers(0, 5))  # padding, not necessarily aligned
        fields.append(SimpleNamespace(name=name, offset=offset, datatype=datatype, count=count))
        offset += struct.calcsize(STRUCT[datatype]) * count
    draw(st.randoms()).shuffle(fields)  # field order in the message need not be offset order
    point_step = offset + draw(st.integers(0, 9))
    return fields, point_step


def _values(draw, datatype: int, count: int) -> list:
    char = STRUCT[datatype]
    if char in "fd":
        width = 32 if char == "f" else 64
        floats = st.floats(width=width, allow_nan=False)
        return draw(st.lists(floats, min_size=count, max_size=count))
    bits = struct.calcsize(char) * 8
    lo, hi = (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if char.islower() else (0, 2**bits - 1)
    return draw(st.lists(st.integers(lo, hi), min_size=count, max_size=count))


@settings(max_examples=150, deadline=None)
@given(layout=layouts(), shape=st.tuples(st.integers(1, 4), st.integers(1, 5)),
       bigendian=st.booleans(), row_pad=st.integers(0, 7), data=st.data())
def test_round_trip_random_layouts(layout, shape, bigendian, row_pad, data):
    fields, point_step = layout
    height, width = shape
    row_step = width * point_step + row_pad
    order = ">" if bigendian else "<"
    buf = bytearray(height * row_step)
    expected = {f.name: np.empty((height, width, f.count)) for f in fields}
    for r in range(height):
        for c in range(width):
            for f in fields:
                values = _values(data.draw, f.datatype, f.count)
                fmt = order + STRUCT[f.datatype] * f.count
                struct.pack_into(fmt, buf, r * row_step + c * point_step + f.offset, *values)
                expected[f.name][r, c] = values
    msg = SimpleNamespace(height=height, width=width, fields=fields, is_bigendian=bigendian,
                          point_step=point_step, row_step=row_step, data=bytes(buf))
    cloud = cloud_to_array(msg)
    assert cloud.shape == (height, width)
    assert cloud.dtype.itemsize == point_step
    for f in fields:
        got = cloud[f.name].astype(np.float64).reshape(height, width, f.count)
        if STRUCT[f.datatype] == "f":  # packed as float32: compare at float32 precision
            want = expected[f.name].astype(np.float32).astype(np.float64)
        else:
            want = expected[f.name]
        np.testing.assert_array_equal(got, want)


def test_ouster_example_layout_reads_padded_fields():
    """The ouster_example 2.x layout of the city bag: t at byte 20, 48-byte points."""
    fields = [SimpleNamespace(name=n, offset=o, datatype=d, count=1) for n, o, d in
              [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("t", 20, 6), ("reflectivity", 24, 4),
               ("ring", 26, 2), ("ambient", 28, 4), ("range", 32, 6)]]
    dtype = fields_dtype(fields, 48, False)
    assert dtype.itemsize == 48 and dtype.fields["range"][1] == 32
    point = bytearray(48)
    struct.pack_into("<fff", point, 0, 1.0, 2.0, 3.0)
    struct.pack_into("<IHBxH", point, 20, 123456, 77, 5, 900)
    struct.pack_into("<I", point, 32, 4321)
    msg = SimpleNamespace(height=1, width=1, fields=fields, is_bigendian=False, point_step=48,
                          row_step=48, data=np.frombuffer(bytes(point), np.uint8))
    cloud = cloud_to_array(msg)
    got = {name: cloud[name][0, 0] for name in dtype.names}
    assert got == {"x": 1.0, "y": 2.0, "z": 3.0, "t": 123456, "reflectivity": 77, "ring": 5,
                   "ambient": 900, "range": 4321}


@pytest.mark.parametrize(
    "field, point_step, match",
    [
        (dict(name="x", offset=0, datatype=9, count=1), 4, "datatype 1-8"),
        (dict(name="x", offset=2, datatype=7, count=1), 4, "inside the 4-byte point"),
        (dict(name="", offset=0, datatype=7, count=1), 4, "empty name"),
    ],
)
def test_bad_fields_raise_one_sentence(field, point_step, match):
    with pytest.raises(LidarEnhError, match=match):
        fields_dtype([field], point_step, False)


def test_short_data_raises():
    fields = [dict(name="x", offset=0, datatype=7, count=1)]
    msg = SimpleNamespace(height=2, width=3, fields=fields, is_bigendian=False, point_step=4,
                          row_step=12, data=bytes(20))
    with pytest.raises(LidarEnhError, match="expected at least 24 bytes"):
        cloud_to_array(msg)


def test_big_endian_unorganized_cloud_gives_the_same_frame():
    """A big-endian PointCloud2's fields reach the compiled projection loops in native order."""
    from lidarenh.io.clouds.to_frame import unorganized_frame

    rng = np.random.default_rng(3)
    n = 4096
    elevation = np.radians(np.repeat(np.linspace(15, -15, 16), n // 16))
    azimuth = np.tile(np.linspace(-np.pi, np.pi, n // 16, endpoint=False), 16)
    distance = rng.uniform(2, 20, n)
    little = np.zeros(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4")])
    little["x"] = distance * np.cos(elevation) * np.cos(azimuth)
    little["y"] = distance * np.cos(elevation) * np.sin(azimuth)
    little["z"] = distance * np.sin(elevation)
    little["intensity"] = rng.uniform(0, 500, n)
    big = little.astype([(name, ">f4") for name in little.dtype.names])
    a = unorganized_frame(little, columns=256, stamp_ns=0)
    b = unorganized_frame(big, columns=256, stamp_ns=0)
    assert (a.point_index >= 0).mean() > 0.9
    assert np.array_equal(a.point_index, b.point_index)
    assert np.array_equal(a.signal, b.signal) and np.array_equal(a.xyz, b.xyz)
