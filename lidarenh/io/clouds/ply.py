"""PLY point clouds, read with plyfile: the ``vertex`` element of ascii, binary little- and
big-endian files.

plyfile parses the header and every element; this module keeps the vertex element's scalar
properties as a structured array in native byte order (writable) and turns a library error
into one sentence naming the file. List properties (``property list uchar int
vertex_indices``), in the vertex element or in other elements (a mesh's faces), are left out:
a point cloud has no use for them. Why plyfile and not a reader of our own:
docs/architecture.md, "Readers".
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from plyfile import PlyData, PlyParseError

from lidarenh.errors import fail


def read_ply(path: str | Path) -> np.ndarray:
    """Read the vertices of a PLY file into a (N,) structured array of its properties.

    Raises LidarEnhError naming the file on a malformed header, a missing vertex element,
    or truncated data.
    """
    path = Path(path)
    with path.open("rb") as file:
        magic = file.read(4)
    if magic.rstrip(b"\r\n") != b"ply":
        raise fail(path, "a PLY file starting with 'ply'", f"{magic!r}")
    try:
        with warnings.catch_warnings():  # numpy.loadtxt on an ascii row's empty list
            warnings.filterwarnings("ignore", "loadtxt. input contained no data", UserWarning)
            data = PlyData.read(str(path))
    except (PlyParseError, ValueError, IndexError, EOFError) as exc:
        found = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:160]
        raise fail(path, "a PLY file (ascii or binary) with a vertex element", found) from None
    names = [element.name for element in data.elements]
    if "vertex" not in names:
        raise fail(path, "a PLY vertex element", f"elements {', '.join(names) or 'none'}")
    vertex = data["vertex"].data
    scalars = [n for n in vertex.dtype.names if vertex.dtype.fields[n][0].kind != "O"]
    native = np.dtype([(n, vertex.dtype.fields[n][0].newbyteorder("=")) for n in scalars])
    out = np.empty(len(vertex), native)  # plyfile's array may map the file: copied out
    for name in scalars:
        out[name] = vertex[name]
    return out
