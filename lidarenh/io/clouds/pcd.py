"""PCD (Point Cloud Library) files, read with pypcd4 (``binary_compressed`` through liblzf).

pypcd4 parses the header and decodes ``DATA ascii``, ``binary`` and ``binary_compressed``;
this module gives its result the shape the rest of lidarenh reads (a numpy structured array
with the file's field names, ``COUNT > 1`` fields as sub-arrays, PCL's ``_`` padding fields
dropped, organized clouds flat and row-major; read-only for ``binary`` data, which it views
in place) and turns a library error into one
sentence naming the file. The header is checked here before the data are read, so a
truncated file says how many bytes it lacks (:func:`pcd_problem` does that from the header
alone, for a folder reader that skips damaged scans). Why pypcd4 and not a reader of our own:
docs/architecture.md, "Readers".
"""

from __future__ import annotations

import struct
import warnings
from pathlib import Path

import lzf  # liblzf (python-neo-lzf), which pypcd4 decodes binary_compressed data with
import numpy as np
from numpy.lib import recfunctions
from pypcd4 import MetaData, PointCloud

from lidarenh.errors import fail

HEAD_LINES = 10  # the header lines pypcd4 reads (VERSION ... DATA), comments not counted
_HEADER = "a PCD header (FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, POINTS, DATA)"


def read_pcd(path: str | Path) -> np.ndarray:
    """Read a PCD file into a (N,) structured array with the file's fields.

    Raises LidarEnhError (one sentence naming the file) on a malformed header, an unknown
    DATA kind, truncated data or a corrupt compressed block.
    """
    path = Path(path)
    with path.open("rb") as file:
        meta, offset, tokens = _header(path, file)
        problem = _size_problem(meta, offset, path.stat().st_size, file)
        if problem:
            raise fail(path, f"{meta.points} {meta.data.value} points", problem)
        file.seek(0)
        try:
            if meta.data.value == "binary_compressed" and max(meta.count, default=1) > 1:
                data = _compressed_sub_arrays(file, offset, meta)
            else:
                with warnings.catch_warnings():  # numpy.loadtxt warns on an empty ascii body
                    warnings.simplefilter("ignore", UserWarning)
                    data = PointCloud.from_fileobj(file).pc_data
        # TypeError: pypcd4 1.5 takes len() of liblzf's None (a stream that decodes to more
        # bytes than the size field says)
        except (ValueError, RuntimeError, IndexError, TypeError, struct.error) as exc:
            why = _first_line(exc)
            if isinstance(exc, TypeError) and meta.data.value == "binary_compressed":
                why = "corrupt LZF data (they do not decode to the bytes the block says)"
            raise fail(path, f"{meta.points} points of {meta.data.value} PCD data", why) from None
    if len(data) != meta.points:
        raise fail(path, f"{meta.points} {meta.data.value} points", f"{len(data)}")
    return _as_fields(data, meta, tokens)


def pcd_problem(path: Path, size: int) -> str | None:
    """Why the PCD at `path` (of `size` bytes) cannot be whole, from its header: binary data
    shorter than POINTS x the point size, a compressed block shorter than its size field."""
    with path.open("rb") as file:
        meta, offset, _ = _header(path, file)
        return _size_problem(meta, offset, size, file)


def write_pcd(path: str | Path, points: np.ndarray, data: str = "binary") -> Path:
    """Write a (N,) structured array as a PCD v0.7 file (`data`: ascii/binary/binary_compressed).

    Fields must be numeric scalars or 1-D sub-arrays; they are written little-endian (ascii
    values with every digit of their float64 ``repr``, binary_compressed through liblzf).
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
    if data == "ascii":  # integers as integers, floats with every digit of their repr
        columns = [np.asarray(flat[n]).reshape(len(flat), -1).tolist() for n in fields]
        rows = zip(*columns, strict=True) if columns else ([] for _ in range(len(flat)))
        body = "".join(" ".join(repr(v) for part in row for v in part) + "\n"
                       for row in rows).encode()
    elif data == "binary":
        body = flat.tobytes()
    elif data == "binary_compressed":
        raw = b"".join(np.ascontiguousarray(flat[n]).tobytes() for n in fields)
        # liblzf returns None when the output would pass its bound: incompressible data grow
        # by at most one byte in 32 (a literal run's control byte)
        packed_data = lzf.compress(raw, len(raw) + len(raw) // 32 + 16) if raw else b""
        body = struct.pack("<II", len(packed_data), len(raw)) + packed_data
    else:
        raise ValueError(f"data must be ascii, binary or binary_compressed, got {data!r}")
    path.write_bytes(header.encode() + body)
    return path


def _header(path: Path, file) -> tuple[MetaData, int, list[str]]:
    """pypcd4's header of the open `file` (read the way pypcd4 reads it), the byte offset of
    the data, and the FIELDS tokens as written (``_`` for padding); checked for what pypcd4
    would read wrongly or refuse with a traceback (fields without a size, a name twice)."""
    lines: list[str] = []
    for raw in file:
        line = raw.decode("ascii", errors="replace").strip()
        if not line or line.startswith("#"):
            continue
        lines.append(line)
        if line.startswith("DATA") or len(lines) >= HEAD_LINES:
            break
    offset = file.tell()
    try:
        meta = MetaData.parse_header(lines)
    except ValueError as exc:  # pydantic's ValidationError: the first field it refused
        raise fail(path, _HEADER, _refused(exc)) from None
    counts = {len(meta.fields), len(meta.size), len(meta.type), len(meta.count)}
    if len(counts) != 1:
        raise fail(path, "as many SIZE, TYPE and COUNT entries as FIELDS",
                   f"{len(meta.fields)} fields, {len(meta.size)} sizes, {len(meta.type)} "
                   f"types, {len(meta.count)} counts")
    bad = [(n, t, s) for n, t, s in zip(meta.fields, meta.type, meta.size, strict=True)
           if s not in ((4, 8) if t == "F" else (1, 2, 4, 8))]
    if bad:
        raise fail(path, "PCD fields F of 4 or 8 bytes, U/I of 1, 2, 4 or 8",
                   f"field {bad[0][0]} TYPE {bad[0][1]} SIZE {bad[0][2]}")
    tokens = next(line.split()[1:] for line in lines if line.split()[0].upper() == "FIELDS")
    twice = [n for i, n in enumerate(tokens) if n != "_" and n in tokens[:i]]
    if twice:
        raise fail(path, "distinct PCD field names", f"field {twice[0]!r} twice")
    return meta, offset, tokens


def _size_problem(meta: MetaData, offset: int, size: int, file) -> str | None:
    """Binary data shorter than POINTS x the point size, or a compressed block shorter than
    its size field (`file`: open at `offset`)."""
    body = size - offset
    itemsize = meta.build_dtype().itemsize
    if meta.data.value == "binary" and body < meta.points * itemsize:
        return f"{body} bytes of data for {meta.points} points of {itemsize} (truncated)"
    if meta.data.value != "binary_compressed" or meta.points == 0:
        return None
    file.seek(offset)
    sizes = file.read(8)
    if len(sizes) < 8:
        return f"{body} bytes, short of the 8-byte size header of the compressed block"
    packed, raw = struct.unpack("<II", sizes)
    if raw != meta.points * itemsize:
        return f"a compressed block of {raw} bytes for {meta.points} points of {itemsize}"
    if body < 8 + packed:
        return f"{body - 8} bytes of LZF data, the header says {packed} (truncated)"
    return None


def _compressed_sub_arrays(file, offset: int, meta: MetaData) -> np.ndarray:
    """A binary_compressed block with ``COUNT > 1`` fields, in pypcd4's column dtype. PCL
    stores such a field as one block of COUNT values per point (pcd_io.cpp,
    writeBinaryCompressed); pypcd4 reads it as COUNT blocks of one value per point, which
    scrambles it. liblzf decodes, the blocks are laid out here."""
    dtype = meta.build_dtype()
    file.seek(offset)
    packed, raw = struct.unpack("<II", file.read(8))
    block = lzf.decompress(file.read(packed), raw)
    if block is None or len(block) != raw:
        raise ValueError(f"corrupt LZF data (they do not decode to the {raw} bytes the block says)")
    out = np.empty(meta.points, dtype)
    column, start = 0, 0
    for count, size in zip(meta.count, meta.size, strict=True):
        names = dtype.names[column : column + count]
        values = np.frombuffer(block, dtype[names[0]], meta.points * count, start)
        for i, name in enumerate(names):
            out[name] = values[i::count]
        column, start = column + count, start + meta.points * count * size
    return out


def _as_fields(data: np.ndarray, meta: MetaData, tokens: list[str]) -> np.ndarray:
    """pypcd4's points as lidarenh reads them: a ``COUNT > 1`` field one sub-array (pypcd4
    splits it into ``COUNT`` columns), ``_`` padding fields dropped."""
    names, formats, offsets, column, packed = [], [], [], 0, True
    for token, count in zip(tokens, meta.count, strict=True):
        start = data.dtype.fields[data.dtype.names[column]]
        if token != "_":
            names.append(token)
            formats.append(start[0] if count == 1 else (start[0], (count,)))
            offsets.append(start[1])
        packed &= token != "_"
        column += count
    view = data.view(np.dtype({"names": names, "formats": formats, "offsets": offsets,
                               "itemsize": data.dtype.itemsize}))
    # padding squeezed out by a copy; otherwise pypcd4's own array (read-only for binary
    # data, a view of the file's bytes: a copy would cost more than the read)
    return view if packed else recfunctions.repack_fields(view)


def _refused(exc: ValueError) -> str:
    """What pypcd4's header check (a pydantic ValidationError) refused first, in words."""
    errors = exc.errors() if hasattr(exc, "errors") else []
    if not errors:
        return _first_line(exc)
    loc, kind, msg = errors[0]["loc"], errors[0]["type"], errors[0]["msg"]
    key = str(loc[0]).upper()
    if kind == "missing" and len(loc) == 1:
        return f"no {key} line"
    if kind == "missing":
        return f"a {key} line of {loc[1]} entries"
    return f"{key} {msg[0].lower()}{msg[1:]}" + (f" (entry {loc[1] + 1})" if len(loc) > 1 else "")


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return (text.splitlines() or [type(exc).__name__])[0][:120]
