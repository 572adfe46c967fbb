"""PLY point clouds: the ``vertex`` element of ascii, binary little- and big-endian files.

Only the vertex element is read (faces and other elements after it are ignored); its scalar
properties become the fields of a structured array, in native byte order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.errors import fail

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_FORMATS = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}


def read_ply(path: str | Path) -> np.ndarray:
    """Read the vertices of a PLY file into a (N,) structured array of its properties.

    Raises LidarEnhError naming the file on a malformed header, a missing vertex element,
    list properties before or in the vertex element, or truncated data.
    """
    path = Path(path)
    blob = path.read_bytes()
    if not blob.startswith(b"ply"):
        raise fail(path, "a PLY file starting with 'ply'", f"{blob[:12]!r}")
    end = blob.find(b"end_header")
    if end < 0:
        raise fail(path, "a PLY header ending in end_header", "no end_header")
    start = blob.find(b"\n", end) + 1
    fmt, elements = _parse_header(path, blob[:end].decode("ascii", errors="replace"))
    names = [e[0] for e in elements]
    if "vertex" not in names:
        raise fail(path, "a PLY vertex element", f"elements {', '.join(names) or 'none'}")
    before = elements[: names.index("vertex")]
    _, count, props = elements[names.index("vertex")]
    if any(p[0] == "list" for _, _, ps in before + [("vertex", count, props)] for p in ps):
        raise fail(path, "a PLY vertex element without list properties before or in it",
                   "list properties")
    order = _FORMATS[fmt]
    if order is None:
        return _read_ascii(path, blob[start:], sum(c for _, c, _ in before), count, props)
    skip = sum(c * sum(np.dtype(t).itemsize for t, _ in ps) for _, c, ps in before)
    dtype = np.dtype([(name, order + t) for t, name in props])
    need = start + skip + count * dtype.itemsize
    if len(blob) < need:
        raise fail(path, f"{count} binary vertices ({count * dtype.itemsize} bytes)",
                   f"{max(0, len(blob) - start - skip)} bytes")
    points = np.frombuffer(blob, dtype=dtype, count=count, offset=start + skip)
    return points.astype(dtype.newbyteorder("="))


def _parse_header(path: Path, text: str) -> tuple[str, list[tuple[str, int, list]]]:
    """The data format and the elements as (name, count, [(type, name) | ("list", ...)])."""
    fmt = None
    elements: list[tuple[str, int, list]] = []
    for line in text.splitlines()[1:]:
        tokens = line.split()
        if not tokens or tokens[0] in ("comment", "obj_info"):
            continue
        if tokens[0] == "format":
            fmt = tokens[1] if len(tokens) > 1 else ""
            if fmt not in _FORMATS:
                raise fail(path, "PLY format ascii, binary_little_endian or binary_big_endian",
                           f"format {fmt}")
        elif tokens[0] == "element" and len(tokens) == 3 and tokens[2].isdigit():
            elements.append((tokens[1], int(tokens[2]), []))
        elif tokens[0] == "property" and elements and len(tokens) >= 3:
            if tokens[1] == "list":
                elements[-1][2].append(("list", *tokens[2:]))
            elif tokens[1] in _TYPES:
                elements[-1][2].append((_TYPES[tokens[1]], tokens[2]))
            else:
                raise fail(path, "a PLY property type such as float or uchar",
                           f"{tokens[1]!r}")
        else:
            raise fail(path, "a PLY header line (format, element, property)", f"{line[:40]!r}")
    if fmt is None:
        raise fail(path, "a PLY format line", "none")
    return fmt, elements


def _read_ascii(path: Path, body: bytes, skip_lines: int, count: int, props: list) -> np.ndarray:
    """Vertices of an ascii PLY: one line each, after `skip_lines` lines of other elements."""
    lines = body.splitlines()[skip_lines : skip_lines + count]
    if len(lines) < count:
        raise fail(path, f"{count} ascii vertices", f"{len(lines)} lines")
    try:
        table = np.array([line.split()[: len(props)] for line in lines], dtype=np.float64)
    except ValueError:
        raise fail(path, f"{len(props)} numbers per ascii vertex", "a short or bad line") from None
    out = np.empty(count, dtype=[(name, t) for t, name in props])
    for i, (_, name) in enumerate(props):
        out[name] = table[:, i]
    return out
