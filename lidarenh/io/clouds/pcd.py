"""PCD (Point Cloud Library) files: ``DATA ascii``, ``binary`` and ``binary_compressed``.

The header names the fields; a point is read as a numpy structured array with those names and
types (``F``/``U``/``I`` of 1, 2, 4 or 8 bytes, ``COUNT > 1`` as a sub-array). PCL's ``_``
padding fields are dropped. Organized clouds (``HEIGHT > 1``) are returned flat, row-major.
Compressed data is LZF-compressed and stored field by field (all x, then all y, ...).
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from lidarenh.errors import fail
from lidarenh.io.clouds.lzf import lzf_compress, lzf_decompress

_TYPES = {"F": "f", "U": "u", "I": "i"}
HEAD_BYTES = 65536  # the header is looked for in this many first bytes (then in all)
_HEADER_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT",
                "POINTS", "DATA")


def read_pcd(path: str | Path) -> np.ndarray:
    """Read a PCD file into a (N,) structured array with the file's fields.

    Raises LidarEnhError (one sentence naming the file) on a malformed header, an unknown
    DATA kind, truncated data or a corrupt compressed block.
    """
    path = Path(path)
    blob = _read_writable(path)
    head = blob[:HEAD_BYTES].tobytes()
    if b"DATA" not in head:  # a header longer than HEAD_BYTES (long comments)
        head = blob.tobytes()
    header, offset = _parse_header(path, head)
    names, file_dtype = _file_dtype(path, header)
    count = _point_count(path, header)
    kind = header["DATA"][0].lower()
    body = memoryview(blob)[offset:]
    if kind == "ascii":
        points = _read_ascii(path, body, file_dtype, count)
    elif kind == "binary":
        need = count * file_dtype.itemsize
        if len(body) < need:
            raise fail(path, f"{count} binary points ({need} bytes)", f"{len(body)} bytes")
        # over the writable buffer read once: no copy (a fifth of a frame's cost)
        points = np.frombuffer(blob, dtype=file_dtype, count=count, offset=offset)
    elif kind == "binary_compressed":
        points = _read_compressed(path, body, file_dtype, count)
    else:
        raise fail(path, "PCD DATA ascii, binary or binary_compressed", f"DATA {kind}")
    return _drop_padding(points, names)


def pcd_problem(path: Path, size: int) -> str | None:
    """Why the PCD at `path` (of `size` bytes) cannot be whole, from its header: binary data
    shorter than POINTS x the point size, a compressed block shorter than its size field."""
    with path.open("rb") as file:
        head = file.read(HEAD_BYTES)
    header, offset = _parse_header(path, head)
    _, file_dtype = _file_dtype(path, header)
    count = _point_count(path, header)
    kind = header["DATA"][0].lower()
    body = size - offset
    if kind == "binary" and body < count * file_dtype.itemsize:
        return f"{body} bytes of data for {count} points of {file_dtype.itemsize} (truncated)"
    if kind == "binary_compressed" and len(head) >= offset + 8:
        packed = struct.unpack_from("<I", head, offset)[0]
        if body < 8 + packed:
            return f"{body - 8} bytes of LZF data, the header says {packed} (truncated)"
    return None


def _read_writable(path: Path) -> np.ndarray:
    """The file's bytes, read once into a writable uint8 array (a bytearray would be zeroed
    first: a tenth of a BALM frame's read)."""
    with path.open("rb") as file:
        blob = np.empty(os.fstat(file.fileno()).st_size, np.uint8)
        read = file.readinto(blob)
    return blob if read == len(blob) else blob[:read]  # shrank while being read


def write_pcd(path: str | Path, points: np.ndarray, data: str = "binary") -> Path:
    """Write a (N,) structured array as a PCD v0.7 file (`data`: ascii/binary/binary_compressed).

    Fields must be numeric scalars or 1-D sub-arrays; they are written little-endian.
    """
    path = Path(path)
    points = np.asarray(points).reshape(-1)
    fields, sizes, types, counts = [], [], [], []
    packed = []
    for name in points.dtype.names:
        base, shape = points.dtype.fields[name][0].base, points.dtype.fields[name][0].shape
        fields.append(name)
        sizes.append(str(base.itemsize))
        types.append({"f": "F", "u": "U", "i": "I"}[base.kind])
        counts.append(str(int(np.prod(shape)) if shape else 1))
        packed.append((name, base.newbyteorder("<"), shape))
    dtype = np.dtype(packed)
    flat = np.empty(len(points), dtype=dtype)
    for name in dtype.names:
        flat[name] = points[name]
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(fields)}\nSIZE {' '.join(sizes)}\nTYPE {' '.join(types)}\n"
        f"COUNT {' '.join(counts)}\nWIDTH {len(flat)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {len(flat)}\nDATA {data}\n"
    )
    if data == "ascii":
        columns = [np.asarray(flat[n], dtype=np.float64).reshape(len(flat), -1) for n in fields]
        table = np.hstack(columns) if columns else np.empty((len(flat), 0))
        body = "".join(" ".join(repr(float(v)) for v in row) + "\n" for row in table).encode()
    elif data == "binary":
        body = flat.tobytes()
    elif data == "binary_compressed":
        raw = b"".join(np.ascontiguousarray(flat[n]).tobytes() for n in fields)
        packed_data = lzf_compress(raw)
        body = struct.pack("<II", len(packed_data), len(raw)) + packed_data
    else:
        raise ValueError(f"data must be ascii, binary or binary_compressed, got {data!r}")
    path.write_bytes(header.encode() + body)
    return path


def _parse_header(path: Path, blob: bytes) -> tuple[dict[str, list[str]], int]:
    """Header entries (key -> tokens) and the byte offset where the data starts."""
    header: dict[str, list[str]] = {}
    offset = 0
    while offset < len(blob):
        end = blob.find(b"\n", offset)
        end = len(blob) if end < 0 else end
        line = blob[offset:end].decode("ascii", errors="replace").strip()
        offset = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        if key.upper() not in _HEADER_KEYS:
            raise fail(path, "a PCD header line (FIELDS, SIZE, TYPE, ..., DATA)", f"{line[:40]!r}")
        header[key.upper()] = values
        if key.upper() == "DATA":
            break
    missing = [k for k in ("FIELDS", "SIZE", "TYPE", "DATA") if k not in header]
    if missing:
        raise fail(path, "a PCD header with FIELDS, SIZE, TYPE and DATA", f"no {missing[0]} line")
    if not header["DATA"]:
        raise fail(path, "a DATA kind after DATA", "nothing")
    return header, offset


def _file_dtype(path: Path, header: dict[str, list[str]]) -> tuple[list[str], np.dtype]:
    """Field names as in the file and the packed little-endian dtype of one point."""
    names, sizes, types = header["FIELDS"], header["SIZE"], header["TYPE"]
    counts = header.get("COUNT", ["1"] * len(names))
    if not (len(names) == len(sizes) == len(types) == len(counts)):
        raise fail(path, "as many SIZE, TYPE and COUNT entries as FIELDS",
                   f"{len(names)} fields, {len(sizes)} sizes, {len(types)} types, "
                   f"{len(counts)} counts")
    packed, seen = [], set()
    for i, (name, size, kind, count) in enumerate(zip(names, sizes, types, counts, strict=True)):
        if kind.upper() not in _TYPES or size not in ("1", "2", "4", "8") or not count.isdigit():
            raise fail(path, "PCD field types F/U/I of 1, 2, 4 or 8 bytes",
                       f"field {name} TYPE {kind} SIZE {size} COUNT {count}")
        if kind.upper() == "F" and size not in ("4", "8"):
            raise fail(path, "float fields of 4 or 8 bytes", f"field {name} of {size} bytes")
        key = f"_pad{i}" if name == "_" else name
        if key in seen:
            raise fail(path, "distinct field names", f"field {name!r} twice")
        seen.add(key)
        base = np.dtype(f"<{_TYPES[kind.upper()]}{size}")
        packed.append((key, base, (int(count),)) if int(count) != 1 else (key, base))
    return names, np.dtype(packed)


def _point_count(path: Path, header: dict[str, list[str]]) -> int:
    """POINTS, or WIDTH x HEIGHT when POINTS is absent."""
    try:
        if "POINTS" in header:
            return int(header["POINTS"][0])
        return int(header["WIDTH"][0]) * int(header.get("HEIGHT", ["1"])[0])
    except (KeyError, IndexError, ValueError):
        raise fail(path, "a POINTS or WIDTH/HEIGHT count in the PCD header", "none") from None


def _read_ascii(path: Path, body: memoryview, dtype: np.dtype, count: int) -> np.ndarray:
    """Parse whitespace-separated values, one point per line."""
    per_point = sum(int(np.prod(dtype.fields[n][0].shape or (1,))) for n in dtype.names)
    try:
        values = np.array(bytes(body).split(), dtype=np.float64)
    except ValueError:
        raise fail(path, "numbers in the ascii PCD data", "text that is not a number") from None
    if values.size < count * per_point:
        raise fail(path, f"{count} ascii points of {per_point} values",
                   f"{values.size} values")
    table = values[: count * per_point].reshape(count, per_point)
    out = np.empty(count, dtype=dtype)
    col = 0
    for name in dtype.names:
        sub = dtype.fields[name][0]
        width = int(np.prod(sub.shape or (1,)))
        out[name] = table[:, col : col + width].reshape((count, *sub.shape)).astype(sub.base)
        col += width
    return out


def _read_compressed(path: Path, body: memoryview, dtype: np.dtype, count: int) -> np.ndarray:
    """LZF block: uint32 compressed size, uint32 raw size, data stored field by field."""
    if len(body) < 8:
        raise fail(path, "a binary_compressed size header (8 bytes)", f"{len(body)} bytes")
    packed_size, raw_size = struct.unpack_from("<II", body, 0)
    need = count * dtype.itemsize
    if raw_size != need:
        raise fail(path, f"{need} bytes of compressed points", f"a block of {raw_size} bytes")
    if len(body) < 8 + packed_size:
        raise fail(path, f"{packed_size} bytes of LZF data", f"{len(body) - 8} bytes")
    raw = lzf_decompress(body[8 : 8 + packed_size], raw_size, where=str(path))
    out = np.empty(count, dtype=dtype)
    pos = 0
    for name in dtype.names:
        field_dtype = dtype.fields[name][0]
        per_point = field_dtype.itemsize // field_dtype.base.itemsize
        values = np.frombuffer(raw, dtype=field_dtype.base, count=count * per_point, offset=pos)
        out[name] = values.reshape((count, *field_dtype.shape))
        pos += field_dtype.itemsize * count
    return out


def _drop_padding(points: np.ndarray, names: list[str]) -> np.ndarray:
    """Drop PCL's ``_`` padding fields, keeping the others in file order."""
    if "_" not in names:
        return points
    keep = [n for n in points.dtype.names if not n.startswith("_pad")]
    out = np.empty(len(points), dtype=[(n, points.dtype.fields[n][0]) for n in keep])
    for name in keep:
        out[name] = points[name]
    return out
