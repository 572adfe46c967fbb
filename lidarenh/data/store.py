"""Prepared store: the frames of many recordings as memory-mappable arrays, for fast training.

Layout of a store directory::

    DIR/manifest.json                 sensor geometry, source fingerprints, channels, split
    DIR/<recording id>/<channel>.npy        (N, H, W) float32, sensor units (range in metres)
    DIR/<recording id>/<channel>_valid.npy  (N, H, W) bool, True = valid pixel

Validity is per channel (:func:`channel_valid`): range and reflectivity are valid where the
sensor got a return; signal and near-IR are light measured at every pixel, so they are also
valid without a return wherever the sensor reported a value (sky, out-of-range walls).

:func:`prepare_store` is idempotent (same inputs -> "up to date", nothing written) and atomic:
it writes into ``DIR.tmp-<pid>-XXXX`` and renames that onto DIR only when complete, so an
interrupted run leaves either no DIR or the previous valid store.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from lidarenh import __version__
from lidarenh.data.fingerprint import fingerprint
from lidarenh.data.image_store import image_source_entry, write_image_recording
from lidarenh.data.manifest import MANIFEST, STORE_FORMAT, ScanRef, StoredRecording
from lidarenh.data.split import Holdout, assign_split, check_names, parse_holdout
from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.atomic import clean_stale, staging_dir, swap_into_place
from lidarenh.io.clouds.quality import ring_check_note
from lidarenh.io.frame import CHANNELS, LidarFrame
from lidarenh.io.images import ImageSource, parse_image_source
from lidarenh.io.paths import split_query
from lidarenh.io.recording import Recording, read_or_skip
from lidarenh.io.sources import open_recording

if TYPE_CHECKING:
    from rich.progress import Progress

def channel_valid(frame: LidarFrame, channel: str) -> np.ndarray:
    """(H, W) bool validity of `channel` in `frame` (see the module docstring)."""
    returned = frame.range > 0
    if channel in ("signal", "near_ir"):
        return returned | (frame.channel(channel) > 0)
    frame.channel(channel)  # raises naming the file when the recording lacks it
    return returned


class PreparedStore:
    """Read side of a store; arrays are memory-mapped lazily, once per process.

    Pickles without its open maps, so DataLoader workers each map the files themselves.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        manifest = self.path / MANIFEST
        if not manifest.is_file():
            raise fail(self.path, "a prepared store (a folder with manifest.json)", "no manifest")
        self.manifest = _read_manifest(manifest)
        try:
            self.recordings = [StoredRecording.from_dict(r) for r in self.manifest["recordings"]]
        except (ValueError, KeyError, TypeError) as exc:
            raise fail(manifest, "a lidarenh store manifest", f"unreadable JSON ({exc})") from None
        if self.manifest.get("format") != STORE_FORMAT:
            raise fail(
                manifest, f"store format {STORE_FORMAT}", f"format {self.manifest.get('format')}"
            )
        self._by_id = {r.id: r for r in self.recordings}
        self._maps: dict[tuple[str, str], np.ndarray] = {}

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_maps": {}}

    def __len__(self) -> int:
        return sum(r.shape[0] for r in self.recordings)

    def recording(self, rec_id: str) -> StoredRecording:
        return self._by_id[rec_id]

    def scans(self, split: str | None = None) -> list[ScanRef]:
        """Every non-empty scan, or those of one split (``"train"`` / ``"val"``), in order."""
        return [
            ScanRef(r.id, i)
            for r in self.recordings
            for i, s in enumerate(r.split)
            if s != "empty" and (split is None or s == split)
        ]

    def image(self, ref: ScanRef, channel: str) -> np.ndarray:
        """(H, W) float32 read-only view, sensor units (range in metres)."""
        return self._array(ref.recording, channel)[ref.index]

    def valid(self, ref: ScanRef, channel: str) -> np.ndarray:
        """(H, W) bool read-only view, True = valid pixel of `channel`."""
        return self._array(ref.recording, f"{channel}_valid")[ref.index]

    def _array(self, rec_id: str, name: str) -> np.ndarray:
        key = (rec_id, name)
        if key not in self._maps:
            rec = self._by_id[rec_id]
            channel = name.removesuffix("_valid")
            if channel not in rec.channels:
                raise LidarEnhError(
                    f"{rec.source}: channel {channel!r} is absent from this recording "
                    f"(it has {', '.join(rec.channels)})"
                )
            self._maps[key] = np.load(self.path / rec_id / f"{name}.npy", mmap_mode="r")
        return self._maps[key]


def prepare_store(
    sources: Sequence[str | Path | dict | Recording],
    out: str | Path,
    *,
    holdout: str | Sequence[str] | dict | None = None,
    val_fraction: float = 0.0,
    overwrite: bool = False,
    progress: bool = True,
) -> Path:
    """Write the frames of `sources` into a prepared store at `out`; returns `out`.

    Args:
        sources: recording paths (anything :func:`lidarenh.io.sources.open_recording` reads,
            reader options as a query: ``dataset?seq=00``), already opened recordings, or
            folders of lidar images with their channel and scale (``DIR?channel=signal&
            scale=256`` or a dict, see :mod:`lidarenh.io.images`; no geometry, no points).
        out: store directory. An existing store of other inputs is rebuilt; an existing
            folder that is not a store is refused.
        holdout: scans/recordings for validation (see :mod:`lidarenh.data.split`).
        val_fraction: tail fraction of each other recording for validation.
        overwrite: rebuild even when the store is up to date.
        progress: show a rich progress bar.
    """
    from rich.console import Console
    from rich.progress import Progress

    console = Console(stderr=True, quiet=not progress, soft_wrap=True)
    out = Path(out)
    held = parse_holdout(holdout)
    entries = [_source_entry(s) for s in sources]
    if not entries:
        raise LidarEnhError("prepare: expected at least one source, found none")
    check_names(held, [_names(i, path)[2] for i, (_, path, _) in enumerate(entries)])
    clean_stale(out, MANIFEST)
    old = _existing_manifest(out)
    prints = [e[2] for e in entries]
    if old is not None and not overwrite and _same_sources(old, prints):
        recs = [StoredRecording.from_dict(r) for r in old["recordings"]]
        split = _split(recs, held, val_fraction)
        if split == [r.split for r in recs]:
            console.print(f"store {out} is up to date ({sum(len(s) for s in split)} scans)")
            return out
        for rec, labels in zip(recs, split, strict=True):
            rec.split = labels
        _write_manifest(out, _manifest(recs, held, val_fraction))
        console.print(f"store {out}: split updated, arrays unchanged")
        return out
    tmp = staging_dir(out)
    try:
        with Progress(console=console, transient=True, disable=not console.is_terminal) as bar:
            recs = [
                _write_recording(tmp, i, src, path, fp, bar)
                for i, (src, path, fp) in enumerate(entries)
            ]
        for rec, labels in zip(recs, _split(recs, held, val_fraction), strict=True):
            rec.split = labels
        _write_manifest(tmp, _manifest(recs, held, val_fraction))
        swap_into_place(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    console.print(f"store {out}: {sum(r.shape[0] for r in recs)} scans written")
    return out


def _split(recs: list[StoredRecording], held: Holdout, val_fraction: float) -> list[list[str]]:
    """Per-scan labels: "train" / "val" by :func:`assign_split`, "empty" for empty scans."""
    split = assign_split([(r.names, r.shape[0]) for r in recs], held, val_fraction)
    for rec, labels in zip(recs, split, strict=True):
        for k in rec.empty:
            labels[k] = "empty"
    return split


def _source_entry(source: str | Path | dict | Recording) -> tuple[object, Path, dict]:
    if not isinstance(source, Recording):
        image = parse_image_source(source)  # a folder of lidar images, channels declared
        if image is not None:
            return image_source_entry(image)
        base, query = split_query(source)
        if query:  # reader options after the path, e.g. a KITTI dataset?seq=00
            path = base.resolve()
            if not path.exists():
                raise fail(path, "a recording (bag, pcap, osf or folder of clouds)", "no such file")
            text = "&".join(f"{k}={v}" for k, v in sorted(query.items()))
            return f"{path}?{text}", path, {**fingerprint(path), "options": query}
    path = Path(source.path if isinstance(source, Recording) else source).resolve()
    if not path.exists():
        raise fail(path, "a recording (bag, pcap, osf or folder of clouds)", "no such file")
    return source, path, fingerprint(path)


def _names(i: int, path: Path) -> tuple[str, str, list[str]]:
    """(id in the store, stem, every name a hold-out may use) of source number `i`."""
    stem = path.stem if path.is_file() else path.name
    rec_id = f"{i:02d}-{stem}"
    return rec_id, stem, sorted({path.name, stem, rec_id})


def _write_recording(
    root: Path, i: int, source: object, path: Path, fp: dict, bar: Progress
) -> StoredRecording:
    if isinstance(source, ImageSource):
        rec_id, _, names = _names(i, path)
        return write_image_recording(root / rec_id, rec_id, names, source, fp, bar)
    if isinstance(source, Recording):
        rec = source
    else:
        rec = open_recording(source if isinstance(source, str) and "?" in source else path)
    n = len(rec)
    if n == 0:
        raise fail(path, "at least one scan", "none")
    rec_id, stem, names = _names(i, path)
    folder = root / rec_id
    folder.mkdir()
    arrays: dict[str, np.ndarray] = {}
    stamps: list[int] = []
    channels: list[str] = []
    task = bar.add_task(f"{path.name}", total=n)
    empty: list[int] = []
    unread: list[int] = []
    for k in range(n):
        frame = read_or_skip(rec, k)  # a file that does not read: one warning, kept out
        if frame is None or not frame.valid.any():  # e.g. the sensor still starting
            (unread if frame is None else empty).append(k)  # numbering kept, no data
            stamps.append(int(frame.stamp_ns if frame is not None else rec.stamps_ns[k]))
            bar.advance(task)
            continue
        frame.validate()
        if not arrays:
            channels = frame.channels_present()
            for c in channels:
                arrays[c] = _open(folder / f"{c}.npy", np.float32, (n, *frame.shape))
                arrays[f"{c}_valid"] = _open(folder / f"{c}_valid.npy", bool, (n, *frame.shape))
        elif frame.channels_present() != channels or frame.shape != arrays["range"].shape[1:]:
            raise fail(
                path,
                f"every scan with channels {channels} of size {arrays['range'].shape[1:]}",
                f"scan {k} with {frame.channels_present()} of size {frame.shape}",
            )
        for c in channels:
            arrays[c][k] = frame.channel(c)
            arrays[f"{c}_valid"][k] = channel_valid(frame, c)
        stamps.append(int(frame.stamp_ns))
        bar.advance(task)
    if not arrays:
        raise fail(path, "scans with returns", f"{n} empty scans")
    if empty:
        bar.console.print(f"{path.name}: {len(empty)} empty scans kept out of training: {empty}")
    if unread:
        bar.console.print(f"{path.name}: {len(unread)} unreadable scans kept out of training: "
                          f"{unread}")
    note = ring_check_note(rec, path.name)  # unorganized clouds: rows, kept, steps off
    if note:
        bar.console.print(note)
    for a in arrays.values():
        a.flush()
    del arrays
    return StoredRecording(
        id=rec_id,
        source=str(path),
        names=names,
        shape=(n, rec.geometry.H, rec.geometry.W),
        channels=channels,
        absent=[c for c in CHANNELS if c not in channels],
        split=["train"] * n,
        stamps_ns=stamps,
        geometry=rec.geometry.to_dict(),
        fingerprint=fp,
        empty=sorted(empty + unread),
    )


def _open(path: Path, dtype, shape: tuple[int, ...]) -> np.ndarray:
    return np.lib.format.open_memmap(path, mode="w+", dtype=dtype, shape=shape)


def _manifest(recs: list[StoredRecording], held: Holdout, val_fraction: float) -> dict:
    return {
        "format": STORE_FORMAT,
        "lidarenh_version": __version__,
        "holdout": held,
        "val_fraction": val_fraction,
        "recordings": [r.to_dict() for r in recs],
    }


def _write_manifest(folder: Path, manifest: dict) -> None:
    tmp = folder / f"{MANIFEST}.tmp-{os.getpid()}"
    tmp.write_text(json.dumps(manifest, indent=1))
    os.replace(tmp, folder / MANIFEST)  # atomic: readers see the old or the new manifest


def _existing_manifest(out: Path) -> dict | None:
    if not out.exists():
        return None
    if not out.is_dir() or not (out / MANIFEST).is_file():
        if out.is_dir() and not any(out.iterdir()):
            out.rmdir()
            return None
        raise fail(out, "an empty folder or a prepared store to (re)write", "other content")
    manifest = _read_manifest(out / MANIFEST)
    # a store of another format is rebuilt ({} matches no sources); anything else is refused
    return manifest if manifest.get("format") == STORE_FORMAT else {}


def _read_manifest(path: Path) -> dict:
    """The JSON object of a store's manifest; a corrupt or foreign one is an error, because
    the folder it sits in would otherwise be replaced (it may be a user's own folder)."""
    expected = "a lidarenh store manifest (or an empty folder) to rewrite"
    try:
        manifest = json.loads(path.read_bytes())
    except (ValueError, OSError) as exc:  # UnicodeDecodeError and JSONDecodeError included
        raise fail(path, expected, f"unreadable JSON ({' '.join(str(exc).split())[:80]})") from None
    if not isinstance(manifest, dict):
        raise fail(path, expected, f"a JSON {type(manifest).__name__}, not an object")
    if "format" not in manifest or not isinstance(manifest.get("recordings"), list):
        raise fail(path, expected, "a JSON object without 'format' and 'recordings'")
    return manifest


def _same_sources(manifest: dict, prints: list[dict]) -> bool:
    return [r["fingerprint"] for r in manifest.get("recordings", [])] == prints


__all__ = [
    "MANIFEST",
    "STORE_FORMAT",
    "PreparedStore",
    "ScanRef",
    "StoredRecording",
    "channel_valid",
    "prepare_store",
]
