"""Folders of lidar images (8/16-bit PNG, .npy) as SR / colorization training and SR scoring
sources: the real TIERS OS0-128 signal PNGs, and channel folders exported from a real bag."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lidarenh.cli import main as lidarenh_main
from lidarenh.data.split import parse_holdout
from lidarenh.data.store import PreparedStore, prepare_store
from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.images import ImageFolder, parse_image_source
from lidarenh.io.sources import open_recording
from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
TIERS = "real/tiers-os0-128-signal-png"
LAB_BAG = "bags/os0-128-lab-2scans"
IMAGES = 10  # of the 300 TIERS images: enough for a split, quick to train on


@pytest.fixture(scope="module")
def tiers(tmp_path_factory) -> Path:
    """A folder of the first IMAGES real TIERS signal PNGs (links to the shared files)."""
    source = shared_path(TIERS)
    folder = tmp_path_factory.mktemp("tiers") / "tiers-signal"
    folder.mkdir()
    for png in sorted(source.glob("*.png"))[:IMAGES]:
        (folder / png.name).symlink_to(png)
    return folder


def entry(folder: Path) -> str:
    return f"{folder}?channel=signal&scale=256"


def test_the_tiers_folder_is_signal_in_photon_units():
    folder = ImageFolder(entry(shared_path(TIERS)))
    assert len(folder) == 300 and folder.shape == (128, 2048) and folder.channels == ["signal"]
    image, valid = folder.image(3, "signal")
    raw = np.asarray(Image.open(folder.files["signal"][3]))
    assert folder.files["signal"][3].name == "image_0006.png"  # every 2nd frame, natural order
    assert image.dtype == np.float32 and image.shape == (128, 2048)
    np.testing.assert_array_equal(image, raw.astype(np.float32) * 256)
    np.testing.assert_array_equal(valid, raw > 0)
    assert 0.99 < valid.mean() < 1.0  # signal is light measured almost everywhere


def test_string_and_mapping_entries_agree(tiers):
    as_text = parse_image_source(entry(tiers))
    as_map = parse_image_source({"path": str(tiers), "channel": "signal", "scale": 256})
    assert as_text == as_map and parse_image_source(as_text.text) == as_text
    multi = parse_image_source({"path": str(tiers), "channels": {"reflectivity": 1, "signal": 2}})
    assert multi.scales == (("signal", 2.0), ("reflectivity", 1.0))  # canonical order
    assert parse_image_source(str(tiers)) is None  # a plain path is not an image entry
    with pytest.raises(ConfigError, match="declares its channel and scale"):
        parse_image_source(f"{tiers}?channel=signal")
    with pytest.raises(ConfigError, match="'colour' is not one of"):
        parse_image_source(f"{tiers}?channel=colour&scale=1")
    with pytest.raises(ConfigError, match="positive number"):
        parse_image_source(f"{tiers}?channel=signal&scale=0")


def test_a_contiguous_block_is_held_out(tiers, tmp_path):
    assert parse_holdout("tiers-signal:6-9") == {"tiers-signal": [6, 7, 8, 9]}
    assert parse_holdout({"tiers-signal": "6-9"}) == {"tiers-signal": [6, 7, 8, 9]}
    with pytest.raises(ConfigError, match="FIRST <= LAST"):
        parse_holdout("tiers-signal:9-6")
    out = prepare_store([entry(tiers)], tmp_path / "store", holdout="tiers-signal:6-9",
                        progress=False)
    store = PreparedStore(out)
    (rec,) = store.recordings
    assert rec.split == ["train"] * 6 + ["val"] * 4
    assert rec.channels == ["signal"] and rec.shape == (IMAGES, 128, 2048)
    assert rec.geometry == {}  # no sensor geometry: never turned into points
    ref = store.scans("val")[0]
    png = np.asarray(Image.open(tiers / "image_0012.png"))  # image 6
    np.testing.assert_array_equal(store.image(ref, "signal"), png.astype(np.float32) * 256)
    # a new scale is a new source: the store is rebuilt, not reported up to date
    prepare_store([f"{tiers}?channel=signal&scale=1"], out, progress=False)
    assert PreparedStore(out).image(ref, "signal").max() <= 255


def sr_args(source: str, run_dir: Path, *extra: str) -> list[str]:
    """A tiny CARN on signal images: crops of 32 x 128, batch 2, the last 3 images held out."""
    return [
        "fit", "--config", str(ROOT / "configs/trainer/default.yaml"),
        "--config", str(ROOT / "configs/sr/quickstart.yaml"),
        "--data.simulate=null", f"--data.sources=[{source}]", "--data.channel=signal",
        "--data.holdout=[tiers-signal:7-9]", "--data.val_fraction=0",
        "--data.crop=[32, 128]", "--data.crops_per_scan=1", "--data.batch_size=2",
        "--data.val_batch_size=1",
        "--data.num_workers=0", f"--data.store_dir={run_dir / 'work'}",
        "--model.net.init_args.features=8", f"--trainer.logger.init_args.save_dir={run_dir}",
        f"--trainer.default_root_dir={run_dir}", "--trainer.enable_model_summary=false",
        *extra,
    ]


@pytest.fixture(scope="module")
def signal_ckpt(tiers, tmp_path_factory) -> Path:
    """An SR checkpoint trained 2 steps on the TIERS images (a mapping entry in data.sources)."""
    run = tmp_path_factory.mktemp("sr")
    source = f"{{path: {tiers}, channel: signal, scale: 256}}"
    # one epoch of 2 steps, so that its validation runs (val/psnr for the best checkpoint)
    cli = tool("train_sr").cli_main(sr_args(
        source, run, "--trainer.max_epochs=1", "--trainer.limit_train_batches=2",
        "--trainer.limit_val_batches=1", "--trainer.log_every_n_steps=1"))
    assert cli.trainer.global_step == 2
    assert cli.datamodule.scans("val") and len(cli.datamodule.scans("train")) == 7
    return next(run.rglob("last.ckpt"))


def test_sr_trains_on_tiers_pngs_in_fast_dev_run(tiers, tmp_path):
    cli = tool("train_sr").cli_main(sr_args(entry(tiers), tmp_path,
                                                      "--trainer.fast_dev_run=true"))
    assert cli.trainer.global_step == 1
    assert cli.model.hparams.channel == "signal"
    batch = next(iter(cli.datamodule.train_dataloader()))
    assert batch["hr"].shape == (2, 1, 32, 128) and batch["lr"].shape == (2, 1, 16, 64)
    assert batch["source"][0] == str(tiers.resolve())


def test_sr_quality_scores_an_image_folder(signal_ckpt, tiers, tmp_path, capsys):
    # The same images as float .npy photon counts (scale 1) must score exactly alike.
    npy = tmp_path / "tiers-npy"
    npy.mkdir()
    for png in sorted(tiers.glob("*.png")):
        np.save(npy / f"{png.stem}.npy", np.asarray(Image.open(png)).astype(np.float32) * 256)
    module = tool("sr_quality")
    assert module.main([str(signal_ckpt), f"{entry(tiers)}:8",
                        f"{npy}?channel=signal&scale=1:8"]) == 0
    out = capsys.readouterr().out
    rows = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) > 4 and parts[1] in ("sr", "bicubic", "nearest"):
            rows.setdefault(parts[1], []).append([float(v) for v in parts[2:5]])
    assert {m: len(r) for m, r in rows.items()} == {"sr": 2, "bicubic": 2, "nearest": 2}
    for method, (png_row, npy_row) in rows.items():
        assert png_row == npy_row, method
    assert "tiers-signal:8" in out and "tiers-npy:8" in out
    # MAE in photon counts (scale 256 applied): more than one 8-bit step, under the 16-bit top
    assert 256 < rows["bicubic"][0][2] < 65536


@pytest.fixture(scope="module")
def lab_channels(tmp_path_factory) -> Path:
    """The real OS0-128 lab bag exported as users hold Ouster images: one 16-bit PNG folder
    per channel (signal_image, nearir_image, reflec_image; range_image in 4 mm units, as the
    ouster_example driver writes it)."""
    rec = open_recording(shared_path(LAB_BAG))
    root = tmp_path_factory.mktemp("lab") / "lab-images"
    folders = {"signal": "signal_image", "near_ir": "nearir_image",
               "reflectivity": "reflec_image", "range": "range_image"}
    for name in folders.values():
        (root / name).mkdir(parents=True)
    for i, frame in enumerate(rec):
        for channel, name in folders.items():
            values = frame.channel(channel) / (0.004 if channel == "range" else 1)
            image = np.clip(np.round(values), 0, 65535).astype(np.uint16)
            Image.fromarray(image).save(root / name / f"{i:06d}.png")
    return root


def colour_args(source: str, root: Path, holdout: str) -> list[str]:
    return [
        "fit", "--trainer.accelerator=cpu", "--trainer.logger=false",
        "--trainer.enable_progress_bar=false", "--trainer.enable_model_summary=false",
        f"--trainer.default_root_dir={root}", "--trainer.fast_dev_run=1",
        "--model.net=lidarenh.nets.colorizer.Colorizer", "--model.net.widths=[8,16,32,32]",
        "--model.net.blocks=[1,1,1,1]", "--model.net.stem=8",
        "--model.critic=lidarenh.nets.critic.PatchCritic", "--model.critic.width=8",
        "--model.phases=[{name: generator, epochs: 1}]",
        f"--data.sources=[{source}]", f"--data.holdout=[{holdout}]", "--data.val_fraction=0",
        "--data.crop=[32,128]", "--data.batch_size=1", "--data.num_workers=0",
        "--data.crops_per_scan=1", f"--data.store_dir={root / 'work'}",
    ]


def test_colorization_trains_on_channel_image_folders(lab_channels, tmp_path):
    source = (f"{{path: {lab_channels}, channels: {{signal: 1, near_ir: 1, reflectivity: 1, "
              f"range: 0.004}}}}")
    cli = tool("train_colorize").cli_main(colour_args(source, tmp_path,
                                                                "lab-images:1"))
    assert cli.trainer.global_step == 1
    store = cli.datamodule.stores[0]
    assert store.recordings[0].channels == ["range", "signal", "near_ir", "reflectivity"]
    frame = open_recording(shared_path(LAB_BAG))[1]
    ref = cli.datamodule.scans("val")[0][1]
    assert ref.index == 1
    np.testing.assert_allclose(store.image(ref, "range"), frame.range, atol=2.1e-3)  # 4 mm units


def test_colorization_of_signal_only_images_is_one_sentence(tiers, tmp_path, capsys):
    main = tool("train_colorize").main
    import sys

    argv = sys.argv
    sys.argv = ["train/colorize.py", *colour_args(entry(tiers), tmp_path, "tiers-signal:9")]
    try:
        assert main() == 2
    finally:
        sys.argv = argv
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and err[0].startswith("train/colorize.py: error: ")
    assert "tiers-signal" in err[0] and "near_ir and reflectivity" in err[0]


def test_mixed_sizes_are_one_sentence_and_exit_2(tiers, tmp_path, capsys):
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    for png in sorted(tiers.glob("*.png"))[:3]:
        (mixed / png.name).symlink_to(png.resolve())
    Image.fromarray(np.ones((64, 1024), np.uint8)).save(mixed / "image_0005.png")
    assert lidarenh_main(["prepare", entry(mixed), "--out", str(tmp_path / "store")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "image_0005.png" in err[0]
    assert "128 x 2048" in err[0] and "64 x 1024" in err[0]
    assert not (tmp_path / "store").exists()  # nothing half-written


def test_images_are_never_sampled_for_odometry(tiers, capsys):
    from lidarenh.odometry.scans import open_for_odometry
    from lidarenh.odometry.settings import RecordingSpec

    for path in (str(tiers), entry(tiers)):
        with pytest.raises(LidarEnhError, match="folder of lidar images.*no points"):
            open_for_odometry(RecordingSpec(path=path), deskew=False)
        assert lidarenh_main(["info", path]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "odometry" in err[0]
