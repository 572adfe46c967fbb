"""A folder of lidar images (:mod:`lidarenh.io.images`) written into a prepared store.

The arrays are those of a recording (``<channel>.npy`` (N, H, W) float32 in sensor units and
``<channel>_valid.npy`` bool), so SR and colour pairs read both alike. What an image folder
lacks is recorded as absent rather than invented: its manifest entry has ``geometry`` ``{}``
(no sensor geometry: it cannot be turned into points) and ``stamps_ns`` 0 (files carry no
stamps; scan numbers are the files' natural order). Images without a valid pixel are kept
as "empty", as empty scans are.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from lidarenh.data.fingerprint import fingerprint
from lidarenh.data.manifest import StoredRecording
from lidarenh.errors import fail
from lidarenh.io.frame import CHANNELS
from lidarenh.io.images import ImageFolder, ImageSource

if TYPE_CHECKING:
    from rich.progress import Progress


def image_source_entry(source: ImageSource) -> tuple[ImageSource, Path, dict]:
    """(source, resolved folder, fingerprint) for prepare_store; the fingerprint covers the
    declared channels and scales, so a new scale re-prepares the store."""
    path = source.path.resolve()
    if not path.is_dir():
        raise fail(path, "a folder of lidar images (.png, .npy)", "no such folder")
    return source, path, {**fingerprint(path), "images": source.text}


def write_image_recording(folder: Path, rec_id: str, names: list[str], source: ImageSource,
                          fp: dict, bar: Progress) -> StoredRecording:
    """Write every image of `source` into `folder` (created by the caller's staging).

    Returns:
        the manifest entry, split all "train" (the store assigns the split afterwards).

    Raises:
        LidarEnhError: what :class:`ImageFolder` rejects (images of mixed sizes, channel
            folders with different file names, unreadable or non-grey files).
    """
    images = ImageFolder(source)
    n, (h, w) = len(images), images.shape
    folder.mkdir()
    task = bar.add_task(f"{images.path.name}", total=n)
    empty = []
    for channel in images.channels:
        values = np.lib.format.open_memmap(folder / f"{channel}.npy", mode="w+",
                                           dtype=np.float32, shape=(n, h, w))
        valid = np.lib.format.open_memmap(folder / f"{channel}_valid.npy", mode="w+",
                                          dtype=bool, shape=(n, h, w))
        for k in range(n):
            values[k], valid[k] = images.image(k, channel)
            bar.advance(task, 1 / len(images.channels))
        empty.append({k for k in range(n) if not valid[k].any()})
        values.flush()
        valid.flush()
        del values, valid
    no_pixel = sorted(set.intersection(*empty))
    if len(no_pixel) == n:
        raise fail(images.path, "images with valid (non-zero) pixels", f"{n} all-zero images")
    return StoredRecording(
        id=rec_id,
        source=str(images.path.resolve()),
        names=names,
        shape=(n, h, w),
        channels=images.channels,
        absent=[c for c in CHANNELS if c not in images.channels],
        split=["train"] * n,
        stamps_ns=[0] * n,
        geometry={},
        fingerprint=fp,
        empty=no_pixel,
    )
