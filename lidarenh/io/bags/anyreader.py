"""Open a bag with rosbags' AnyReader, turning every way that can fail into one sentence.

rosbags raises its own errors for some damage and plain struct/Unicode/lz4/sqlite errors for
others; none of them may reach the user. The checks here run before rosbags so the sentence
can say what is wrong (no such path, not a bag at all, a truncated ROS1 file, a ROS2 folder
without metadata.yaml).
"""

from __future__ import annotations

import sqlite3
import struct
import warnings
from collections.abc import Iterator
from contextlib import closing, contextmanager
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError, fail

ROS1_MAGIC = b"#ROSBAG V2.0\n"
EXPECTED = "a ROS1 .bag file or a ROS2 bag folder"


def resolve_bag_path(path: Path) -> Path:
    """The path rosbags wants: a .bag file or a ROS2 folder (given its yaml/db3/mcap too)."""
    if not path.exists():
        raise fail(path, EXPECTED, "no such file or folder")
    if path.is_file() and (path.name == "metadata.yaml" or path.suffix in (".db3", ".mcap")):
        if (path.parent / "metadata.yaml").is_file():
            return path.parent
        raise fail(path, "a ROS2 bag folder with metadata.yaml", f"a lone {path.suffix} file")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise fail(path, EXPECTED, "a folder without metadata.yaml")
    return path


def _ros1_problem(path: Path) -> str | None:
    """Why a ROS1 file cannot be a readable bag, from its first bytes, or None if it may be."""
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(4096)
    if not head:
        return "an empty file"
    if not head.startswith(ROS1_MAGIC):
        if head.startswith(b"#ROSBAG V1"):
            return "a ROS1 bag of format 1.x (only 2.0 is read; run `rosbag fix` on it)"
        return "a file that does not start with the ROS1 bag header (#ROSBAG V2.0)"
    # The bag header record says where the index starts; past the end means truncated.
    try:
        header_len = struct.unpack_from("<i", head, len(ROS1_MAGIC))[0]
        pos, end = len(ROS1_MAGIC) + 4, len(ROS1_MAGIC) + 4 + header_len
        while pos < end:
            field_len = struct.unpack_from("<i", head, pos)[0]
            name, _, value = head[pos + 4 : pos + 4 + field_len].partition(b"=")
            if name == b"index_pos":
                index_pos = struct.unpack("<Q", value[:8])[0]
                if index_pos == 0:
                    return "a bag without index (an interrupted recording; `rosbag reindex` it)"
                if index_pos >= size:
                    return (f"a truncated bag ({size} bytes, but its index starts at byte "
                            f"{index_pos})")
            pos += 4 + field_len
    except struct.error:
        return "a damaged ROS1 bag header"
    return None


def bag_errors() -> tuple[type[BaseException], ...]:
    """What rosbags and the libraries under it raise for a damaged or unreadable bag.

    rosbags' own errors, and what its readers let through from below: struct (ROS1 records,
    CDR), sqlite3 (ROS2 .db3), yaml (metadata.yaml), zlib/bz2/lz4 (compressed chunks; lz4
    and bz2 say RuntimeError / OSError), UnicodeDecodeError (names, message definitions) and
    EOFError. A TypeError, AttributeError, KeyError ... from lidarenh itself is a bug and
    keeps its traceback.
    """
    import zlib

    import yaml
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as Ros1ReaderError
    from rosbags.rosbag2 import ReaderError as Ros2ReaderError
    from rosbags.serde import SerdeError
    from rosbags.typesys import TypesysError

    return (AnyReaderError, Ros1ReaderError, Ros2ReaderError, SerdeError, TypesysError,
            struct.error, sqlite3.Error, yaml.YAMLError, zlib.error, UnicodeDecodeError,
            EOFError, OSError, RuntimeError)


def _reason(exc: BaseException) -> str:
    """A short, one-line description of an exception from rosbags or below."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 120 else text[:117] + "..."


def _any_reader(any_reader, path: Path, typestore):
    """AnyReader with `typestore` for ROS2 bags that embed no message definitions (older
    rosbag2 recordings); rosbags releases without that keyword use their own types."""
    try:
        return any_reader([path], default_typestore=typestore)
    except TypeError:
        return any_reader([path])


def bag_reader(path: Path):
    """An OPEN rosbags AnyReader on `path` (close it), or LidarEnhError naming the file."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = resolve_bag_path(Path(path))
    if path.is_file():
        problem = _ros1_problem(path)
        if problem:
            raise fail(path, EXPECTED, problem)
    try:
        reader = _any_reader(AnyReader, path, get_typestore(Stores.ROS2_HUMBLE))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reader.open()
    except bag_errors() as exc:
        raise fail(path, EXPECTED, f"a damaged or unreadable bag ({_reason(exc)})") from None
    return reader


def reader_is_open(reader) -> bool:
    """Whether a rosbags AnyReader is open: 0.9 and 0.10 say so in `isopen`; 0.11.9 has no
    `isopen` and keeps an ExitStack in `stack` only while open."""
    if hasattr(reader, "isopen"):
        return bool(reader.isopen)
    return getattr(reader, "stack", None) is not None


@contextmanager
def read_errors(path: Path, what: str) -> Iterator[None]:
    """Turn a reader's failure (see :func:`bag_errors`) while reading `what` from the bag into
    one LidarEnhError sentence."""
    try:
        yield
    except LidarEnhError:
        raise
    except bag_errors() as exc:
        raise fail(path, f"a readable {what}", f"a damaged one ({_reason(exc)})") from None


def message_stamps(reader, path: Path, connections: list) -> np.ndarray:
    """(N,) int64 sorted bag times of the messages on `connections`, without reading them.

    ROS1: rosbags' in-memory index of the bag; ROS2 sqlite3: one query on the timestamp
    column. Anything else (mcap, compressed files, other rosbags versions) falls back to one
    pass over the messages.
    """
    stamps: list[int] | None = []
    for conn in connections:
        index = getattr(getattr(conn, "owner", None), "indexes", None)
        if not isinstance(index, dict) or conn.id not in index:
            stamps = None
            break
        stamps.extend(int(entry.time) for entry in index[conn.id])
    if stamps is None and reader.is2:
        stamps = _sqlite_stamps(path, {c.topic for c in connections})
    if stamps is None:
        stamps = [t for _, t, _ in reader.messages(connections=connections)]
    return np.sort(np.asarray(stamps, dtype=np.int64))


def _sqlite_stamps(folder: Path, topics: set[str]) -> list[int] | None:
    """Message times of `topics` from the .db3 files of a ROS2 folder, or None if not sqlite."""
    files = sorted(folder.glob("*.db3"))
    if not files:
        return None
    marks = ",".join("?" * len(topics))
    query = ("SELECT m.timestamp FROM messages m JOIN topics t ON m.topic_id = t.id "
             f"WHERE t.name IN ({marks})")
    stamps: list[int] = []
    for db in files:
        # immutable: the recording may sit on a read-only disk; nothing is written here
        with closing(sqlite3.connect(f"file:{db}?immutable=1", uri=True)) as conn:
            stamps.extend(row[0] for row in conn.execute(query, sorted(topics)))
    return stamps
