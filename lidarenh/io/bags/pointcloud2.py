"""Read `sensor_msgs/PointCloud2` messages into numpy structured arrays, field by NAME.

Drivers disagree on which fields a cloud has, where they sit and how much padding lies
between them (ouster_example 2.x puts `t` at byte 20 and pads each point to 48 bytes; Velodyne
and Hesai use other layouts), so nothing here assumes an offset: the dtype is built from the
message's own `fields`, `point_step` and `is_bigendian`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from lidarenh.errors import LidarEnhError

# sensor_msgs/PointField datatype codes -> numpy type characters (without byte order).
DATATYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
DATATYPE_NAMES = {
    1: "INT8", 2: "UINT8", 3: "INT16", 4: "UINT16",
    5: "INT32", 6: "UINT32", 7: "FLOAT32", 8: "FLOAT64",
}


def _field_attrs(field: object) -> tuple[str, int, int, int]:
    """(name, offset, datatype, count) of a PointField message or a dict with those keys."""
    get = field.get if isinstance(field, dict) else lambda key: getattr(field, key)
    return str(get("name")), int(get("offset")), int(get("datatype")), int(get("count"))


def fields_dtype(fields: Iterable[object], point_step: int, is_bigendian: bool) -> np.dtype:
    """The structured dtype of one point, built from the cloud's field descriptions.

    Args:
        fields: PointField messages (or dicts) with name, offset (bytes), datatype (1..8,
            INT8..FLOAT64) and count (elements; 0 is read as 1, as some drivers write it).
        point_step: bytes per point; padding after the last field is kept as itemsize.
        is_bigendian: byte order of every field.

    Returns:
        np.dtype with one named field per PointField (a sub-array for count > 1), exact
        offsets and ``itemsize == point_step``.

    Raises:
        LidarEnhError: unknown datatype, duplicate or empty name, or a field that ends past
            ``point_step``.
    """
    order = ">" if is_bigendian else "<"
    names, formats, offsets = [], [], []
    for field in fields:
        name, offset, datatype, count = _field_attrs(field)
        if datatype not in DATATYPES:
            raise LidarEnhError(
                f"point cloud field {name!r}: expected a PointField datatype 1-8, found {datatype}"
            )
        if not name or name in names:
            found = f"{name!r} twice" if name else "an empty name"
            raise LidarEnhError(
                f"point cloud fields: expected unique non-empty names, found {found}"
            )
        count = max(count, 1)
        base = np.dtype(order + DATATYPES[datatype])
        end = offset + base.itemsize * count
        if offset < 0 or end > point_step:
            raise LidarEnhError(
                f"point cloud field {name!r}: expected it inside the {point_step}-byte point, "
                f"found bytes {offset}..{end}"
            )
        names.append(name)
        formats.append(base if count == 1 else (base, (count,)))
        offsets.append(offset)
    return np.dtype(
        {"names": names, "formats": formats, "offsets": offsets, "itemsize": int(point_step)}
    )


def cloud_to_array(msg: object) -> np.ndarray:
    """View a PointCloud2 message's data as a structured array.

    Args:
        msg: a deserialized sensor_msgs/PointCloud2 (rosbags or rclpy style): height, width,
            fields, is_bigendian, point_step, row_step and data (bytes or uint8 array).

    Returns:
        (height, width) structured array with the fields of :func:`fields_dtype`; a view of
        `msg.data` (no copy; rows may be strided when ``row_step`` has padding). Unorganized
        clouds come back as (1, N).

    Raises:
        LidarEnhError: inconsistent sizes (data shorter than the rows it claims).
    """
    height, width = int(msg.height), int(msg.width)
    point_step, row_step = int(msg.point_step), int(msg.row_step)
    dtype = fields_dtype(msg.fields, point_step, bool(msg.is_bigendian))
    data = msg.data
    buffer = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) else data
    buffer = buffer.reshape(-1)
    if height == 0 or width == 0:
        return np.zeros((height, width), dtype=dtype)
    if row_step < width * point_step:
        # Some writers leave row_step at 0 or wrong; a packed layout is the only sane reading.
        row_step = width * point_step
    needed = (height - 1) * row_step + width * point_step
    if buffer.size < needed:
        raise LidarEnhError(
            f"point cloud of {height} x {width} points of {point_step} bytes: expected at least "
            f"{needed} bytes of data, found {buffer.size}"
        )
    if row_step == width * point_step:
        return buffer[: height * row_step].view(dtype).reshape(height, width)
    return np.ndarray(
        shape=(height, width), dtype=dtype, buffer=buffer, strides=(row_step, point_step)
    )


def field_names(array: np.ndarray) -> tuple[str, ...]:
    """Names of the fields of a structured cloud array."""
    return tuple(array.dtype.names or ())
