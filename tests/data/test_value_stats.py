"""Training data value statistics: recorded by a training run, copied by export, and added to
the reference models by train/reference_statistics.py without touching their weights."""

from __future__ import annotations

from pathlib import Path

import lightning as L
import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint, read_checkpoint
from lidarenh.data.datamodule import LidarImageDataModule
from lidarenh.data.store import channel_valid
from lidarenh.data.value_stats import PIXELS_PER_SCAN, p99_span, scan_sample
from lidarenh.errors import LidarEnhError
from lidarenh.export import export_checkpoint
from lidarenh.io.sources import open_recording
from lidarenh.nets.carn import CARN
from lidarenh.runtime import read_card, sha256_file
from lidarenh.training.sr import SRModule
from tests.conftest import REFERENCE_CONFIGS, shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "checkpoints" / "reference"
SIGNAL_STACK = [REFERENCE_CONFIGS["sr-signal-x2.ckpt"]]  # its data: the same in every stage


def test_scan_sample_is_an_even_stride_of_at_most_the_cap():
    image = np.arange(100_000, dtype=np.float32).reshape(100, 1000)
    valid = image % 2 == 0  # 50 000 valid pixels
    sample = scan_sample(image, valid)
    assert len(sample) <= PIXELS_PER_SCAN and sample[0] == 0 and np.all(np.diff(sample) == 6)


def test_a_training_run_records_its_training_split_statistics(tmp_path):
    lab = shared_path("bags/os0-128-lab-2scans")
    dm = LidarImageDataModule([str(lab)], channel="signal", holdout=["os0-128-lab-2scans:1"],
                              val_fraction=0.0, crop=(16, 64), batch_size=2, num_workers=0,
                              crops_per_scan=1, store_dir=str(tmp_path / "store"))
    model = SRModule(CARN(features=4, skip="bicubic"), channel="signal")
    trainer = L.Trainer(fast_dev_run=1, default_root_dir=tmp_path, logger=False,
                        enable_progress_bar=False, enable_model_summary=False)
    trainer.fit(model, datamodule=dm)
    trainer.save_checkpoint(tmp_path / "m.ckpt")
    info = load_checkpoint(tmp_path / "m.ckpt", expected_kind="sr")[1]
    stats = info["value_statistics"]
    assert stats["normalization"] == info["normalization"] and not stats["scale_invariant"]
    sources = stats["channels"]["signal"]["sources"]
    assert list(sources) == ["os0-128-lab-2scans"] and sources["os0-128-lab-2scans"]["scans"] == 1
    frame = open_recording(lab)[0]  # the training scan (scan 1 is held out), read directly
    expected = np.percentile(scan_sample(frame.signal, channel_valid(frame, "signal")), 99)
    assert sources["os0-128-lab-2scans"]["p99"] == pytest.approx(expected)
    assert p99_span(stats, "signal") == (pytest.approx(expected),) * 2


def test_export_copies_the_statistics_into_the_card(tmp_path):
    ckpt = REFERENCE / "sr-signal-x2-fast.ckpt"
    result = export_checkpoint(ckpt, "torchscript", tmp_path / "exported")
    card = read_card(tmp_path / "exported")
    assert card["value_statistics"] == load_checkpoint(ckpt)[1]["value_statistics"]
    assert result.card["value_statistics"]["channels"]["signal"]["pooled"]["scans"] == 261


@pytest.mark.parametrize("name", ["sr-signal-x2", "sr-signal-x2-fast", "camera-carn-m-x2"])
def test_reference_cards_still_match_their_unchanged_graphs(name):
    card = read_card(REFERENCE / name)
    assert card["sha256"] == sha256_file(REFERENCE / name / card["file"])
    assert card["value_statistics"]["channels"]["signal"]


def test_reference_checkpoints_stay_small_and_carry_the_statistics():
    for name in ("sr-signal-x2.ckpt", "sr-signal-x2-fast.ckpt"):
        path = REFERENCE / name
        assert path.stat().st_size < 10 * 2**20
        stats = read_checkpoint(path)["lidarenh"]["value_statistics"]
        assert set(stats["channels"]["signal"]["sources"]) == {
            "tiers-os0-128-signal-png", "balm-os0-64-70scans", "os0-128-lab-2scans",
            "lab-easy-8scans"}


def test_the_tool_keeps_the_weights_and_refuses_a_card_of_another_graph(tmp_path):
    statistics = tool("reference_statistics")
    ckpt = tmp_path / "m.ckpt"
    ckpt.write_bytes((REFERENCE / "sr-signal-x2-fast.ckpt").read_bytes())
    before = statistics.state_sha256(read_checkpoint(ckpt)["state_dict"])
    stats = {"format": 1, "channels": {}}
    assert statistics.write_checkpoint(ckpt, stats) == before
    assert read_checkpoint(ckpt)["lidarenh"]["value_statistics"] == stats
    folder = tmp_path / "card"
    folder.mkdir()
    for f in ("model.json", "model.onnx"):
        (folder / f).write_bytes((REFERENCE / "sr-signal-x2-fast" / f).read_bytes())
    (folder / "model.onnx").write_bytes(b"x" + (folder / "model.onnx").read_bytes())
    card = (folder / "model.json").read_text()
    with pytest.raises(LidarEnhError, match="model.onnx"):
        statistics.write_card(folder, stats)
    assert (folder / "model.json").read_text() == card  # nothing written


@pytest.mark.slow
def test_the_tool_reproduces_the_reference_signal_statistics(tmp_path):
    for relative in ("real/tiers-os0-128-signal-png", "real/balm-os0-64-70scans",
                     "bags/os0-128-lab-2scans"):
        shared_path(relative)
    statistics = tool("reference_statistics")
    args = [str(REFERENCE / "sr-signal-x2.ckpt"), "--check", "--store-dir", str(tmp_path)]
    for config in SIGNAL_STACK:
        args += ["--config", str(config.relative_to(ROOT))]
    import os

    cwd = os.getcwd()
    os.chdir(ROOT)  # the config's sources are relative to the repository root
    try:
        assert statistics.main(args) == 0  # measured again from the real sources: the same numbers
    finally:
        os.chdir(cwd)
    assert torch.load(REFERENCE / "sr-signal-x2.ckpt", weights_only=True)["lidarenh"][
        "value_statistics"]["channels"]["signal"]["sources"]["balm-os0-64-70scans"]["p99"] == 386


def test_colour_training_statistics_cover_its_intensity_channels_and_are_scale_invariant(tmp_path):
    from lidarenh.data.colour_pairs import ColourDataModule
    from lidarenh.data.value_stats import training_statistics

    lab = shared_path("bags/os0-128-lab-2scans")
    dm = ColourDataModule([str(lab)], holdout=["os0-128-lab-2scans:1"], val_fraction=0.0,
                          num_workers=0, store_dir=str(tmp_path / "store"))
    assert training_statistics(dm) == {}  # not set up: nothing measured, nothing invented
    dm.setup("fit")
    stats = training_statistics(dm)["value_statistics"]
    assert stats["scale_invariant"] and stats["normalization"] is None
    assert set(stats["channels"]) == {"signal", "near_ir", "reflectivity"}
    frame = open_recording(lab)[0]
    near_ir = stats["channels"]["near_ir"]["pooled"]
    expected = np.percentile(scan_sample(frame.near_ir, channel_valid(frame, "near_ir")), 50)
    assert near_ir["scans"] == 1 and near_ir["p50"] == pytest.approx(expected)
