"""Fingerprint of a recording on disk, so re-preparing unchanged inputs is a no-op."""

from __future__ import annotations

import hashlib
from pathlib import Path

# Files up to this size are hashed by content (metadata JSON, metadata.yaml, pose files);
# larger ones (the scans themselves) by size and modification time, which is cheap.
CONTENT_HASH_BYTES = 1 << 20


def fingerprint(path: Path) -> dict:
    """Plain-JSON fingerprint of a file or folder.

    Returns:
        ``{"path", "files", "bytes", "mtime_ns", "sha256"}``; ``sha256`` covers every file's
        relative name, size and mtime, and the content of files under 1 MiB. Two fingerprints
        are equal exactly when the inputs are unchanged (or touched without change in a way
        that keeps size and mtime).
    """
    path = Path(path).resolve()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    digest = hashlib.sha256()
    total, newest = 0, 0
    for f in files:
        st = f.stat()
        rel = f.relative_to(path).as_posix() if path.is_dir() else f.name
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
