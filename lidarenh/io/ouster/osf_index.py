"""Random access to an OSF file without ever writing to it.

ouster-sdk reads scan ``i`` of an OSF directly only when the file carries a message and
timestamp index. Files written by older SDKs have none, and ``open_source(..., index=True)``
then rewrites the user's file in place to add one (a reader must never change a recording; a
read-only one would fail). Instead, :func:`readable_osf` gives the file itself when it is
indexed, else an indexed copy in the cache, ``$XDG_CACHE_HOME/lidarenh/osf-index/<sha256>.osf``
(``~/.cache`` when unset), keyed by the content so an edited file gets a new copy.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from lidarenh.io.atomic import AtomicOutput
from lidarenh.io.paths import sha256_file

INDEX_FOLDER = "osf-index"


def cache_folder() -> Path:
    """Where indexed copies of unindexed OSF files are kept."""
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "lidarenh" / INDEX_FOLDER


def is_indexed(path: Path) -> bool:
    """Whether ouster-sdk can seek in the OSF `path` without indexing it (raises ouster-sdk's
    errors for an unreadable file; see :func:`lidarenh.io.ouster.sdk.sdk_errors`)."""
    from ouster.sdk import osf

    reader = osf.Reader(str(path))
    return bool(reader.has_message_idx and reader.has_timestamp_idx)


def readable_osf(sdk, path: Path) -> Path:
    """`path` if it is indexed, else its indexed copy in :func:`cache_folder` (made once)."""
    if is_indexed(path):
        return path
    digest = sha256_file(path)
    target = cache_folder() / f"{digest}.osf"
    if target.is_file():
        return target
    # whole or absent: built beside `target` and renamed onto it; the next run removes what
    # a killed one left (lidarenh.io.atomic)
    with AtomicOutput(target, overwrite=True, what="indexed OSF copy") as staging:
        shutil.copyfile(path, staging)  # content only: a read-only mode is not copied
        sdk.open_source(str(staging), collate=False, sensor_idx=0, index=True).close()
    return target
