"""Stores and SR batches from the real recordings in ../shared/data (skip without them)."""

from pathlib import Path

import numpy as np
import pytest
import torch

from lidarenh.data.datamodule import LidarImageDataModule
from lidarenh.data.store import PreparedStore, ScanRef, prepare_store
from lidarenh.errors import LidarEnhError
from tests.conftest import shared_path

pytestmark = pytest.mark.realdata
HOLDOUT = ["os1-128-city-3scans.bag:2", "os0-128-lab-2scans:1"]


@pytest.fixture(scope="module")
def bags():
    return [shared_path("bags/os1-128-city-3scans.bag"), shared_path("bags/os0-128-lab-2scans")]


@pytest.fixture(scope="module")
def real_store(bags, tmp_path_factory):
    out = tmp_path_factory.mktemp("real") / "store"
    return prepare_store(bags, out, holdout=HOLDOUT, progress=False)


def test_store_of_the_real_bags(bags, real_store, capsys):
    from lidarenh.io.sources import open_recording

    store = PreparedStore(real_store)
    city, lab = store.recordings
    assert city.shape == (3, 128, 1024) and lab.shape == (2, 128, 1024)
    assert city.channels == ["range", "near_ir", "reflectivity"] and city.absent == ["signal"]
    assert lab.channels == ["range", "signal", "near_ir", "reflectivity"]
    assert city.split == ["train", "train", "val"] and lab.split == ["train", "val"]
    frame = open_recording(bags[0])[2]
    ref = ScanRef(city.id, 2)
    assert np.array_equal(store.image(ref, "range"), frame.range)
    assert np.array_equal(store.valid(ref, "range"), frame.range > 0)
    assert store.valid(ref, "range").mean() > 0.5  # a city street: most beams return
    assert city.geometry["pixel_shift_by_row"][:4] == [24, 16, 8, 0]
    prepare_store(bags, real_store, holdout=HOLDOUT)
    assert "up to date" in capsys.readouterr().err


def test_datamodule_on_real_bags(bags, tmp_path):
    dm = LidarImageDataModule(
        [str(b) for b in bags], channel="range", crop=(64, 256), batch_size=2, num_workers=0,
        holdout=HOLDOUT, val_fraction=0.0, crops_per_scan=2, store_dir=str(tmp_path / "work"),
    )
    dm.prepare_data()
    assert (tmp_path / "work" / "store" / "manifest.json").is_file()
    dm.setup("fit")
    batch = next(iter(dm.train_dataloader()))
    assert batch["hr"].shape == (2, 1, 64, 256) and batch["lr"].shape == (2, 1, 32, 128)
    assert batch["hr_mask"].float().mean() > 0.05  # crops are drawn where there are returns
    val = list(dm.val_dataloader())
    held = sorted(
        (Path(s).name, int(i)) for b in val for s, i in zip(b["source"], b["index"], strict=True)
    )
    assert held == [("os0-128-lab-2scans", 1), ("os1-128-city-3scans.bag", 2)]
    hr = val[0]["hr"]
    assert hr.shape == (2, 1, 128, 1024) and torch.isfinite(hr).all()


def test_channel_the_city_bag_lacks(real_store):
    dm = LidarImageDataModule([str(real_store)], channel="signal", num_workers=0)
    dm.setup("fit")
    with pytest.raises(LidarEnhError, match=r"os1-128-city-3scans\.bag: channel 'signal'"):
        dm.train_dataloader()


def test_skip_recordings_without_the_channel(real_store):
    dm = LidarImageDataModule(
        [str(real_store)], channel="signal", num_workers=0, holdout=HOLDOUT,
        skip_missing_channel=True,
    )
    with pytest.warns(UserWarning, match=r"os1-128-city-3scans\.bag: left out, it lacks signal"):
        dm.setup("fit")
    assert [ref.recording for _, ref in dm.scans("val")] == ["01-os0-128-lab-2scans"]
    assert next(iter(dm.train_dataloader()))["hr"].shape[-2:] == (64, 256)
