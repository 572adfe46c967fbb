"""PLY point clouds: the ``vertex`` element of ascii, binary little- and big-endian files.

Only the vertex element is read; its scalar properties become the fields of a structured array,
in native byte order. List properties (``property list uchar int vertex_indices``), in the
vertex element or in elements before it (a face element written first), are stepped over:
a point cloud has no use for them. Elements after the vertex element are not read at all.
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
    or truncated data.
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
    order = _FORMATS[fmt]
    if order is None:
        return _read_ascii(path, blob[start:], sum(c for _, c, _ in before), count, props)
    offset = start
    for name, rows, element_props in before:
        offset = _binary_rows(path, blob, offset, rows, element_props, order, name)[1]
    points, _ = _binary_rows(path, blob, offset, count, props, order, "vertex")
    return points


def _scalar_dtype(props: list, order: str) -> np.dtype:
    """The structured dtype of an element's scalar properties (list properties left out)."""
    return np.dtype([(p[1], order + p[0]) for p in props if p[0] != "list"])


def _binary_rows(
    path: Path, blob: bytes, offset: int, count: int, props: list, order: str, element: str
) -> tuple[np.ndarray, int]:
    """`count` rows of a binary element at `offset`: (their scalar properties as a (count,)
    structured array in native byte order, the offset after them)."""
    dtype = _scalar_dtype(props, order)
    if all(p[0] != "list" for p in props):  # fixed-size rows: one read
        need = count * dtype.itemsize
        if len(blob) < offset + need:
            raise fail(path, f"{count} binary {element} rows ({need} bytes)",
                       f"{max(0, len(blob) - offset)} bytes")
        rows = np.frombuffer(blob, dtype=dtype, count=count, offset=offset)
        return rows.astype(dtype.newbyteorder("=")), offset + need
    # rows of varying length: walk them, keeping the bytes of the scalar properties
    steps = [(np.dtype(order + p[1]), np.dtype(order + p[2])) if p[0] == "list"
             else np.dtype(order + p[0]).itemsize for p in props]
    kept = bytearray()
    for _ in range(count):
        for step in steps:
            if isinstance(step, int):
                kept += blob[offset : offset + step]
                offset += step
                continue
            length_type, item_type = step
            if len(blob) < offset + length_type.itemsize:
                offset = len(blob) + 1  # the length itself is cut off
                break
            length = int(np.frombuffer(blob, length_type, 1, offset)[0])
            offset += length_type.itemsize + length * item_type.itemsize
        if offset > len(blob):
            raise fail(path, f"{count} binary {element} rows with list properties",
                       "data that ends before them")
    rows = np.frombuffer(bytes(kept), dtype=dtype, count=count)
    return rows.astype(dtype.newbyteorder("=")), offset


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
                if len(tokens) != 5 or tokens[2] not in _TYPES or tokens[3] not in _TYPES:
                    raise fail(path, "a PLY list property 'property list <type> <type> <name>'",
                               f"{line[:60]!r}")
                elements[-1][2].append(("list", _TYPES[tokens[2]], _TYPES[tokens[3]],
                                        tokens[4]))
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
    """Vertices of an ascii PLY: one line each, after `skip_lines` lines of other elements
    (one line a row, whatever lists they hold)."""
    lines = body.splitlines()[skip_lines : skip_lines + count]
    if len(lines) < count:
        raise fail(path, f"{count} ascii vertices", f"{len(lines)} lines")
    scalars = [p for p in props if p[0] != "list"]
    try:
        if len(scalars) == len(props):
            rows = [line.split()[: len(props)] for line in lines]
        else:
            rows = [_ascii_scalars(line.split(), props) for line in lines]
        table = np.array(rows, dtype=np.float64).reshape(count, len(scalars))
    except (ValueError, IndexError):
        raise fail(path, f"{len(scalars)} numbers per ascii vertex (lists counted)",
                   "a short or bad line") from None
    out = np.empty(count, dtype=[(p[1], p[0]) for p in scalars])
    for i, (_, name) in enumerate(scalars):
        out[name] = table[:, i]
    return out


def _ascii_scalars(tokens: list[str], props: list) -> list[str]:
    """The scalar tokens of one ascii row: a list is its length then that many items."""
    kept, at = [], 0
    for prop in props:
        if prop[0] == "list":
            at += 1 + int(tokens[at])
        else:
            kept.append(tokens[at])
            at += 1
    if at > len(tokens):
        raise IndexError("row shorter than its lists")
    return kept
