"""Readers never write a user's recording: every shared input kind, opened and read from a
writable copy, keeps every byte and gains no file; the same copy made read-only still reads."""

from __future__ import annotations

import hashlib
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest

from lidarenh.io.images import ImageFolder
from lidarenh.io.sources import open_recording
from tests.conftest import shared_path

# input -> the files of it that are copied (a few scans of the folders keep the copies small)
INPUTS = {
    "bags/os1-128-city-3scans.bag": None,
    "bags/os0-128-lab-2scans": None,
    "ouster/OS-0-32-U1_v2.2.0_1024x10.pcap": ["OS-0-32-U1_v2.2.0_1024x10.json"],
    "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap": ["OS-1-128_v2.3.0_1024x10.json",
                                                  "OS-1-128_v2.3.0_1024x10_lb_n3_poses_kitti.txt"],
    "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf": ["OS-1-128_v2.3.0_1024x10_lb_n3_poses_kitti.txt"],
    "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf": [],
    "spinning/nuscenes": ["clouds/0.pcd", "clouds/1.pcd", "poses/0.txt", "poses/1.txt"],
    "spinning/hilti": ["clouds/0.pcd", "clouds/1.pcd", "poses/0.txt", "poses/1.txt"],
    "spinning/kitti-raw-intensity": ["clouds/0000000000.pcd", "clouds/0000000001.pcd"],
    "real/balm-os0-64-70scans": ["clouds/1630577758.569490.pcd", "clouds/1630577759.068947.pcd",
                                 "poses.tum"],
    "real/tiers-os0-128-signal-png": ["image_0000.png", "image_0002.png"],
}


def copy_input(relative: str, tmp_path: Path) -> Path:
    """A writable copy of the shared input (its side files, or the listed files of a folder)."""
    source = shared_path(relative)
    extra = INPUTS[relative]
    target = tmp_path / source.name
    if source.is_file():
        shutil.copyfile(source, target)
        for name in extra or []:
            shutil.copyfile(source.parent / name, tmp_path / name)
    elif extra is None:
        shutil.copytree(source, target, copy_function=shutil.copyfile)
    else:
        for name in extra:
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source / name, target / name)
    return target


def snapshot(folder: Path) -> dict[str, str]:
    """sha256 of every file under `folder`, by relative path (new files show up too)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def read_first(path: Path) -> np.ndarray:
    """Open `path` the way a user's first command does and return its first image."""
    if path.is_dir() and path.name.endswith("signal-png"):
        image, _ = ImageFolder({"path": str(path), "channel": "signal", "scale": 256}).image(
            0, "signal")
        return image
    recording = open_recording(path)
    assert len(recording) > 0
    frame = recording[0]
    if hasattr(recording, "describe"):
        recording.describe()  # what `lidarenh info` does
    return frame.range


def make_read_only(folder: Path) -> None:
    for p in sorted(folder.rglob("*"), reverse=True):
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    folder.chmod(0o555)


def make_writable(folder: Path) -> None:
    folder.chmod(0o755)
    for p in folder.rglob("*"):
        p.chmod(p.stat().st_mode | stat.S_IWUSR)


@pytest.mark.parametrize("relative", sorted(INPUTS))
def test_reading_leaves_every_byte_and_works_read_only(relative, tmp_path):
    root = tmp_path / "input"
    root.mkdir()
    path = copy_input(relative, root)
    before = snapshot(root)
    first = read_first(path)
    assert snapshot(root) == before, "a reader wrote to or beside the recording"
    make_read_only(root)
    try:
        again = read_first(path)
    finally:
        make_writable(root)
    np.testing.assert_array_equal(again, first)
    assert snapshot(root) == before


def test_unindexed_osf_is_read_through_a_cached_copy(tmp_path, monkeypatch):
    """An OSF without an index is never given to ouster-sdk's in-place indexer."""
    import ouster.sdk

    from lidarenh.io.ouster import osf_index

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    path = copy_input("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf", tmp_path)
    expected = open_recording(path)[1].range
    before = snapshot(tmp_path)
    indexed_calls = []
    real_open = ouster.sdk.open_source

    def spy(url, *args, **kwargs):
        if kwargs.get("index"):
            indexed_calls.append(Path(url))
        return real_open(url, *args, **kwargs)

    # the shared files carry an index: report this one as an older, unindexed file
    monkeypatch.setattr(osf_index, "is_indexed", lambda p: False)
    monkeypatch.setattr(ouster.sdk, "open_source", spy)
    recording = open_recording(path)
    np.testing.assert_array_equal(recording[1].range, expected)
    cache = tmp_path / "cache" / "lidarenh" / "osf-index"
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    assert [p.name for p in cache.iterdir()] == [f"{digest}.osf"]  # no staging file left
    assert indexed_calls and all(cache in p.parents for p in indexed_calls)  # copies only
    open_recording(path)  # a second opening uses the cached copy: no new indexing
    assert len(indexed_calls) == 1
    after = {k: v for k, v in snapshot(tmp_path).items() if not k.startswith("cache")}
    assert after == before
