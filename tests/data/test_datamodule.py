"""LidarImageDataModule and SRPairs: batches, masks, wrap-around crops, splits, config."""

import numpy as np
import pytest
import torch

from lidarenh.data.datamodule import LidarImageDataModule
from lidarenh.data.datasets import SRPairs
from lidarenh.data.store import PreparedStore, ScanRef, prepare_store
from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.preprocess.degrade import degrade
from lidarenh.preprocess.normalize import ChannelNorm


@pytest.fixture
def store(synthetic, tmp_path):
    recs = [synthetic("a.bag", n=4), synthetic("b.bag", n=2, seed=1, channels=("near_ir",))]
    return prepare_store(recs, tmp_path / "store", progress=False)


def test_batches_with_two_workers(store):
    dm = LidarImageDataModule(
        [str(store)], crop=(16, 128), batch_size=4, num_workers=2, holdout=["b.bag:1"],
        val_fraction=0.25, crops_per_scan=2,
    )
    dm.prepare_data()
    dm.setup("fit")
    assert len(dm.scans("train")) == 4 and len(dm.scans("val")) == 2  # a:3 (tail), b:1
    loader = dm.train_dataloader()
    assert loader.persistent_workers and loader.num_workers == 2
    batches = list(loader)
    assert len(batches) == 2  # 4 scans x 2 crops / batch 4
    b = batches[0]
    assert b["hr"].shape == (4, 1, 16, 128) and b["lr"].shape == (4, 1, 8, 64)
    assert b["hr_mask"].dtype == torch.bool and b["lr_mask"].shape == b["lr"].shape
    assert (b["hr"][~b["hr_mask"]] == 0).all() and (b["hr"][b["hr_mask"]] > 0).all()
    # range normalised by 100 m: the synthetic walls are 3-12.6 m
    assert 0.02 < b["hr"][b["hr_mask"]].min() and b["hr"].max() < 0.13
    val = next(iter(dm.val_dataloader()))
    assert val["hr"].shape == (2, 1, 32, 512)  # full scans
    dm.val_batch_size = 1
    assert len(dm.val_dataloader()) == 2
    assert sorted(zip(val["source"], val["index"].tolist(), strict=True)) == [
        (str(store.parent / "a.bag"), 3),
        (str(store.parent / "b.bag"), 1),
    ]
    assert dm.normalization == {"channel": "range", "transform": "linear", "scale": 100.0}


def test_lr_is_degraded_hr_and_crop_wraps(store):
    s = PreparedStore(store)
    ds = SRPairs([s], [(0, ScanRef("00-a", 0))], "signal", 2, "area", crop=(8, 512))
    torch.manual_seed(3)
    sample = ds[0]
    norm = ChannelNorm.for_channel("signal")
    hr_units = norm.inverse(sample["hr"], sample["hr_mask"])
    lr, lr_mask = degrade(hr_units, sample["hr_mask"], 2, "area")
    torch.testing.assert_close(sample["lr"], norm(lr, lr_mask), rtol=1e-5, atol=1e-6)
    assert torch.equal(sample["lr_mask"], lr_mask)
    # a full-width crop is the scan rotated in azimuth: find the rotation and compare
    full = s.image(ScanRef("00-a", 0), "signal")
    hr = hr_units[0].numpy()
    matches = [
        (r, c) for r in range(full.shape[0] - 7) for c in range(512)
        if np.allclose(np.roll(full[r : r + 8], -c, axis=1), hr, rtol=1e-4)
    ]
    assert len(matches) == 1


def test_flip_reverses_azimuth(store):
    s = PreparedStore(store)
    plain = SRPairs([s], [(0, ScanRef("00-a", 1))], "range", crop=None, flip=False)[0]
    flips = [SRPairs([s], [(0, ScanRef("00-a", 1))], "range", flip=True)[0] for _ in range(20)]
    flipped = [f for f in flips if not torch.equal(f["hr"], plain["hr"])]
    assert 0 < len(flipped) < 20
    assert torch.equal(flipped[0]["hr"], plain["hr"].flip(-1))


@pytest.mark.parametrize("mode,lr_shape", [("beams", (8, 512)), ("both", (10, 170))])
def test_scale_and_modes_full_scans(store, mode, lr_shape):
    s = PreparedStore(store)
    scale = 4 if mode == "beams" else 3
    sample = SRPairs([s], [(0, ScanRef("00-a", 0))], "range", scale, mode)[0]
    assert sample["lr"].shape[1:] == lr_shape
    assert sample["hr"].shape[1:] == (lr_shape[0] * scale, 512 if mode == "beams" else 510)


def test_missing_channel_names_file_and_channel(store):
    dm = LidarImageDataModule([str(store)], channel="reflectivity", num_workers=0, crop=(16, 64))
    dm.setup("fit")
    with pytest.raises(LidarEnhError, match=r"b\.bag: channel 'reflectivity' is absent"):
        dm.train_dataloader()


def test_empty_scans_are_in_neither_split(synthetic, tmp_path):
    rec = synthetic("a.bag", n=5, empty_at=(1,))
    out = prepare_store([rec], tmp_path / "s", progress=False)
    dm = LidarImageDataModule([str(out)], num_workers=0, holdout=["a.bag:4"], val_fraction=0)
    dm.setup("fit")
    assert [ref.index for _, ref in dm.scans("train")] == [0, 2, 3]
    assert [ref.index for _, ref in dm.scans("val")] == [4]


def test_bad_config():
    with pytest.raises(ConfigError):
        LidarImageDataModule(["x"], scale=5)
    with pytest.raises(ConfigError):
        LidarImageDataModule(["x"], channel="rgb")
    with pytest.raises(ConfigError):
        LidarImageDataModule(["x"], degradation="bicubic")


def test_crop_too_big_or_not_multiple(store):
    s = PreparedStore(store)
    with pytest.raises(ConfigError, match="larger"):
        SRPairs([s], [(0, r) for r in s.scans()], "range", crop=(64, 256))
    with pytest.raises(ConfigError, match="multiple"):
        SRPairs([s], [(0, r) for r in s.scans()], "range", 3, crop=(16, 128))


def test_source_that_is_no_recording(synthetic, tmp_path):
    a = synthetic("a.bag", n=2)  # a small text file named .bag
    dm = LidarImageDataModule([str(a.path)], store_dir=str(tmp_path / "work"), num_workers=0)
    with pytest.raises(LidarEnhError, match="a.bag"):
        dm.prepare_data()
    assert not (tmp_path / "work" / "store").exists()


def test_lightning_cli_config_schema(store):
    from jsonargparse import ArgumentParser

    parser = ArgumentParser()
    parser.add_class_arguments(LidarImageDataModule, "data")
    cfg = parser.parse_string(
        "data:\n"
        f"  sources: [{store}]\n"
        "  channel: signal\n"
        "  crop: [16, 64]\n"
        "  holdout: [a.bag:1, 'b:0']\n"
        "  simulate: {scene: road, scans: 4}\n"
    )
    init = parser.instantiate(cfg)
    dm = init.data
    assert dm.crop == (16, 64) and dm.holdout == {"a.bag": [1], "b": [0]}
    assert dm.simulate == {"scene": "road", "scans": 4}


def test_simulated_sequence_on_a_fresh_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    sim = {"scene": "corridor", "scans": 2, "sensor": "os1-32", "columns": 512}
    dm = LidarImageDataModule(simulate=sim, crop=(16, 64), batch_size=2, num_workers=0)
    assert dm.store_dir.is_relative_to(tmp_path / "cache" / "lidarenh" / "stores")
    dm.prepare_data()
    sims = sorted(p.name for p in (dm.store_dir / "sim").iterdir())
    assert sims[0].startswith("corridor-2scans")
    dm.setup("fit")
    rec = dm.stores[0].recordings[0]
    assert rec.shape == (2, 32, 512) and "signal" in rec.channels
    batch = next(iter(dm.train_dataloader()))
    assert batch["hr"].shape == (2, 1, 16, 64) and batch["hr_mask"].any()
    # a second module with the same settings finds the sequence and the store
    stamp = (dm.store_dir / "store" / "manifest.json").stat().st_mtime_ns
    again = LidarImageDataModule(simulate=sim, num_workers=0)
    again.prepare_data()
    assert again.store_dir == dm.store_dir
    assert (dm.store_dir / "store" / "manifest.json").stat().st_mtime_ns == stamp


def test_source_weights_repeat_training_scans_only(store):
    dm = LidarImageDataModule(
        [str(store)], crop=(16, 128), batch_size=4, num_workers=0, holdout=["a.bag:3"],
        val_fraction=0.0, crops_per_scan=1, source_weights={"b.bag": 3},
    )
    dm.setup("fit")
    train = dm.scans("train")
    counts = {ref: train.count((s, ref)) for s, ref in set(train)}
    assert counts == {ScanRef("00-a", 0): 1, ScanRef("00-a", 1): 1, ScanRef("00-a", 2): 1,
                      ScanRef("01-b", 0): 3, ScanRef("01-b", 1): 3}
    assert dm.scans("val") == [(0, ScanRef("00-a", 3))]  # held-out scans are not repeated
    assert len(dm.train_dataloader().dataset) == 9


def test_names_of_absent_recordings_are_left_out_with_one_line(store, info_lines):
    """A config's hold-out and source weights for recordings this run lacks (a shipped config
    on other sources) do nothing, and one line each says so; present names still apply."""
    dm = LidarImageDataModule([str(store)], num_workers=0, val_fraction=0.0,
                              holdout=["city.bag:2", "a.bag:1"],
                              source_weights={"c.bag": 2, "b.bag": 3})
    dm.setup("fit")
    assert info_lines == [
        "hold-out 'city.bag' left out: not among this run's recordings (a, b)",
        "source_weights 'c.bag' left out: not among this run's recordings (a, b)",
    ]
    assert dm.scans("val") == [(0, ScanRef("00-a", 1))]
    assert dm.scans("train").count((0, ScanRef("01-b", 0))) == 3
    with pytest.raises(ConfigError, match="expected a whole number >= 1"):
        LidarImageDataModule([str(store)], source_weights={"b.bag": 0})


def test_a_missing_scan_of_a_present_recording_stays_an_error(store):
    dm = LidarImageDataModule([str(store)], num_workers=0, holdout=["city.bag:2", "b.bag:7"])
    with pytest.raises(ConfigError, match="hold-out b.bag:7: the recording has 2 scans"):
        dm.setup("fit")


def test_a_run_without_validation_holds_out_the_last_scans(synthetic, tmp_path, info_lines):
    recs = [synthetic("a.bag", n=5, empty_at=(4,)), synthetic("b.bag", n=2, seed=1),
            synthetic("c.bag", n=1, seed=2)]
    out = prepare_store(recs, tmp_path / "s", progress=False)
    dm = LidarImageDataModule([str(out)], num_workers=0, holdout=["city.bag"], val_fraction=0)
    dm.setup("fit")
    # a: the last 2 usable scans (4 is empty), b: 1 of 2, c: its only scan trains
    assert [(ref.recording, ref.index) for _, ref in dm.scans("val")] == [
        ("00-a", 2), ("00-a", 3), ("01-b", 1)]
    assert [(ref.recording, ref.index) for _, ref in dm.scans("train")] == [
        ("00-a", 0), ("00-a", 1), ("01-b", 0), ("02-c", 0)]
    assert info_lines[1] == ("no validation scans in the hold-out or val_fraction: holding out "
                             "a:2,3 b:1 (the last of each recording; --data.holdout chooses "
                             "others)")
    assert len(dm.val_dataloader().dataset) == 3


def test_gain_augmentation_scales_lr_and_hr_alike(store):
    """One gain per sample, log-uniform in [1/g, g], on LR and HR in sensor units; the crop
    and the masks are those of the same draw without it."""
    s = PreparedStore(store)
    scans = [(0, ScanRef("00-a", 0))]
    norm = ChannelNorm.for_channel("signal")
    gains = []
    for seed in range(8):
        torch.manual_seed(seed)
        plain = SRPairs([s], scans, "signal", crop=(8, 128), flip=True)[0]
        torch.manual_seed(seed)
        aug = SRPairs([s], scans, "signal", crop=(8, 128), flip=True, gain=300.0)[0]
        assert torch.equal(plain["hr_mask"], aug["hr_mask"])
        hr, hr_aug = norm.inverse(plain["hr"]), norm.inverse(aug["hr"])
        g = float(hr_aug.sum() / hr.sum())
        torch.testing.assert_close(hr_aug, hr * g, rtol=1e-4, atol=1e-3)
        torch.testing.assert_close(norm.inverse(aug["lr"]), norm.inverse(plain["lr"]) * g,
                                   rtol=1e-4, atol=1e-3)
        gains.append(g)
    assert all(1 / 300 <= g <= 300 for g in gains) and max(gains) / min(gains) > 10


def test_gain_augmentation_is_for_training_single_scans_only(store):
    dm = LidarImageDataModule([str(store)], channel="signal", crop=(16, 128), num_workers=0,
                              holdout=["a.bag:3"], val_fraction=0.0, skip_missing_channel=True,
                              gain_augment=100.0)
    with pytest.warns(UserWarning, match="b.bag: left out, it lacks signal"):
        dm.setup("fit")
    assert dm.train_dataloader().dataset.gain == 100.0
    assert dm.val_dataloader().dataset.gain == 1.0
    for bad in ({"gain_augment": 0.5}, {"gain_augment": 10.0, "pairs": True}):
        with pytest.raises(ConfigError, match="gain_augment"):
            LidarImageDataModule(["x"], **bad)
