"""Fingerprint of a recording on disk, so re-preparing unchanged inputs is a no-op."""

from __future__ import annotations

import hashlib
from pathlib import Path

from lidarenh.io.ouster.pcap_osf import find_metadata

# Files up to this size are hashed by content (metadata JSON, metadata.yaml, pose files);
# larger ones (the scans themselves) by size and modification time, which is cheap.
CONTENT_HASH_BYTES = 1 << 20


def side_files(path: Path) -> list[Path]:
    """Files a reader takes from beside `path`: the metadata JSON of a .pcap."""
    if path.suffix.lower() == ".pcap":
        meta = find_metadata(path)
        return [meta] if meta is not None else []
    return []


def fingerprint(path: Path) -> dict:
    """Plain-JSON fingerprint of a file or folder (and its :func:`side_files`).

    Returns:
        ``{"path", "files", "bytes", "mtime_ns", "sha256"}``; ``sha256`` covers every file's
        relative name, size and mtime, and the content of files under 1 MiB, so any edit,
        added or removed file changes it (short of rewriting a large file at the same size
        and mtime).
    """
    path = Path(path).resolve()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    files += side_files(path)
    digest = hashlib.sha256()
    total, newest = 0, 0
    for f in files:
        st = f.stat()
        inside = path.is_dir() and f.is_relative_to(path)
        rel = f.relative_to(path).as_posix() if inside else f.name
        digest.update(f"{rel}\0{st.st_size}\0{st.st_mtime_ns}\0".encode())
        if st.st_size <= CONTENT_HASH_BYTES:
            digest.update(f.read_bytes())
        total += st.st_size
        newest = max(newest, st.st_mtime_ns)
    return {
        "path": str(path),
        "files": len(files),
        "bytes": total,
        "mtime_ns": newest,
        "sha256": digest.hexdigest(),
    }
