"""Prepared store: contents, no-op re-run, atomicity under failure and kill, CLI."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lidarenh.cli import main as cli_main
from lidarenh.data.store import PreparedStore, ScanRef, channel_valid, prepare_store
from lidarenh.errors import LidarEnhError

HERE = Path(__file__).parent


def test_store_holds_every_frame_and_mask(synthetic, tmp_path):
    a, b = synthetic("a.bag", n=3), synthetic("b.bag", n=2, seed=1, channels=("near_ir",))
    store = PreparedStore(prepare_store([a, b], tmp_path / "store", progress=False))
    assert [r.shape for r in store.recordings] == [(3, 32, 512), (2, 32, 512)]
    assert store.recordings[1].channels == ["range", "near_ir"]
    assert store.recordings[1].absent == ["signal", "reflectivity"]
    for rec, src in zip(store.recordings, (a, b), strict=True):
        for k in range(rec.shape[0]):
            frame = src[k]
            ref = ScanRef(rec.id, k)
            for c in rec.channels:
                assert np.array_equal(store.image(ref, c), frame.channel(c))
                assert np.array_equal(store.valid(ref, c), channel_valid(frame, c))
    manifest = json.loads((tmp_path / "store" / "manifest.json").read_text())
    assert manifest["recordings"][0]["geometry"]["beams"] == 32
    assert manifest["recordings"][0]["stamps_ns"] == [10**9, 10**9 + 10**8, 10**9 + 2 * 10**8]
    assert manifest["lidarenh_version"]
    with pytest.raises(LidarEnhError, match="b.bag: channel 'signal' is absent"):
        store.image(ScanRef(store.recordings[1].id, 0), "signal")


def test_validity_per_channel(synthetic):
    frame = synthetic("a.bag")[0]
    no_return = frame.range == 0
    assert no_return.any()
    assert not channel_valid(frame, "range")[no_return].any()
    assert not channel_valid(frame, "reflectivity")[no_return].any()
    assert channel_valid(frame, "near_ir")[no_return].all()  # ambient light has no "return"


def test_rerun_is_noop_and_change_rebuilds(synthetic, tmp_path, capsys):
    a = synthetic("a.bag", n=2)
    out = prepare_store([a], tmp_path / "s")
    arrays = sorted(out.rglob("*.npy"))
    stamps = [p.stat().st_mtime_ns for p in arrays]
    prepare_store([a], out)
    assert "up to date" in capsys.readouterr().err
    assert [p.stat().st_mtime_ns for p in arrays] == stamps
    # a new split rewrites only the manifest
    prepare_store([a], out, holdout="a.bag:1")
    assert "split updated" in capsys.readouterr().err
    assert PreparedStore(out).recordings[0].split == ["train", "val"]
    assert [p.stat().st_mtime_ns for p in arrays] == stamps
    # changed input -> rebuilt
    time.sleep(0.01)
    a.path.write_text("changed")
    prepare_store([a], out)
    assert "written" in capsys.readouterr().err


def test_failure_midway_leaves_old_store(synthetic, tmp_path):
    out = prepare_store([synthetic("a.bag", n=2)], tmp_path / "s", progress=False)
    before = (out / "manifest.json").read_text()
    with pytest.raises(RuntimeError, match="injected"):
        prepare_store([synthetic("b.bag", n=4, fail_at=2)], out, progress=False)
    assert (out / "manifest.json").read_text() == before
    assert PreparedStore(out).recordings[0].source.endswith("a.bag")
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("s")) == ["s"]


def test_failure_on_fresh_store_leaves_nothing(synthetic, tmp_path):
    with pytest.raises(RuntimeError):
        prepare_store([synthetic("b.bag", n=3, fail_at=1)], tmp_path / "s", progress=False)
    assert not (tmp_path / "s").exists()
    assert not list(tmp_path.glob("s.tmp-*"))


def test_killed_run_leaves_no_store_and_next_run_cleans_up(synthetic, tmp_path):
    out = tmp_path / "s"
    script = (
        f"import sys; sys.path.insert(0, {str(HERE)!r})\n"
        "from conftest import SyntheticRecording\n"
        "from lidarenh.data.store import prepare_store\n"
        f"rec = SyntheticRecording(__import__('pathlib').Path({str(tmp_path / 'a.bag')!r}),"
        " n=50, delay_s=0.1)\n"
        f"prepare_store([rec], {str(out)!r}, progress=False)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    deadline = time.time() + 60
    while not list(tmp_path.glob("s.tmp-*/*/range.npy")) and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(0.5)  # some scans written, many to go
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not out.exists()
    assert list(tmp_path.glob("s.tmp-*"))  # the half-written folder, never named s
    with pytest.raises(LidarEnhError):
        PreparedStore(out)
    prepare_store([synthetic("a.bag", n=3)], out, progress=False)
    assert not list(tmp_path.glob("s.tmp-*"))
    assert PreparedStore(out).recordings[0].shape[0] == 3


def test_store_moved_aside_by_a_killed_swap_is_restored(synthetic, tmp_path, capsys):
    a = synthetic("a.bag", n=2)
    out = prepare_store([a], tmp_path / "s")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    os.rename(out, tmp_path / f"s.old-{dead.pid}-abcd")  # killed between the two renames
    prepare_store([a], out)
    assert "up to date" in capsys.readouterr().err
    assert PreparedStore(out).recordings[0].shape == (2, 32, 512)
    assert not list(tmp_path.glob("s.old-*"))


def test_empty_scans_keep_their_numbers_and_stay_out_of_training(synthetic, tmp_path):
    rec = synthetic("a.bag", n=4, empty_at=(0, 2))
    out = prepare_store([rec], tmp_path / "s", holdout="a.bag:3", progress=False)
    store = PreparedStore(out)
    entry = store.recordings[0]
    assert entry.empty == [0, 2] and entry.split == ["empty", "train", "empty", "val"]
    assert store.scans() == [ScanRef(entry.id, 1), ScanRef(entry.id, 3)]
    assert not store.valid(ScanRef(entry.id, 0), "range").any()
    assert np.array_equal(store.image(ScanRef(entry.id, 3), "range"), rec[3].range)
    with pytest.raises(LidarEnhError, match="empty scans"):
        prepare_store([synthetic("b.bag", n=2, empty_at=(0, 1))], tmp_path / "t", progress=False)


def test_refuses_a_folder_that_is_not_a_store(synthetic, tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(LidarEnhError, match="not a store|other content"):
        prepare_store([synthetic("a.bag")], tmp_path / "mine", progress=False)
    assert (tmp_path / "mine" / "notes.txt").exists()


def test_cli_bad_input_is_one_sentence(tmp_path, capsys):
    assert cli_main(["prepare", str(tmp_path / "missing.bag"), "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip()
    assert "missing.bag" in err and "no such file" in err and "\n" not in err


def test_reader_refuses_non_store(tmp_path):
    with pytest.raises(LidarEnhError, match="manifest"):
        PreparedStore(tmp_path)
