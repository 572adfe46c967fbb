"""`--trainer.enable_progress_bar=false` and `--trainer.logger false` with the trainer defaults
(which list a RichProgressBar and a LearningRateMonitor) just work: the callbacks they switch
off are left out, everything else stays."""

from __future__ import annotations

from pathlib import Path

import pytest
from lightning.pytorch.callbacks import LearningRateMonitor, ModelCheckpoint, RichProgressBar

from lidarenh.training.trainer_flags import usable_callbacks
from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
CITY_PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"


@pytest.fixture(scope="module")
def city_store(tmp_path_factory):
    """A prepared store of the 3 real OS1-128 city scans (scan 2 held out for validation)."""
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    out = tmp_path_factory.mktemp("store") / "city"
    return prepare_store([open_ouster(shared_path(CITY_PCAP))], out, progress=False)


def sr_args(store: Path, run_dir: Path, *flags: str) -> list[str]:
    """README's command (trainer defaults + quickstart) on the city store, one fast_dev_run step."""
    return [
        "fit",
        "--config", str(ROOT / "configs/trainer/default.yaml"),
        "--config", str(ROOT / "configs/sr/quickstart.yaml"),
        "--data.simulate=null", f"--data.sources=[{store}]",
        "--data.holdout=[OS-1-128_v2.3.0_1024x10_lb_n3.pcap:2]",
        "--data.crop=[32, 128]", "--data.crops_per_scan=2", "--data.batch_size=2",
        "--data.num_workers=0", "--model.net.init_args.features=8",
        f"--trainer.logger.init_args.save_dir={run_dir}", f"--trainer.default_root_dir={run_dir}",
        "--trainer.enable_model_summary=false", "--trainer.fast_dev_run=true",
        *flags,
    ]


def callback_types(trainer) -> set[type]:
    return {type(c) for c in trainer.callbacks}


@pytest.mark.slow  # ~7 s: validation on a full city scan
def test_sr_progress_bar_off_with_the_trainer_defaults(city_store, tmp_path):
    cli = tool("train_sr").cli_main(
        sr_args(city_store, tmp_path, "--trainer.enable_progress_bar=false"))
    assert cli.trainer.global_step == 1 and cli.trainer.progress_bar_callback is None
    assert RichProgressBar not in callback_types(cli.trainer)
    assert {LearningRateMonitor, ModelCheckpoint} <= callback_types(cli.trainer)  # kept


@pytest.mark.slow
def test_sr_logger_off_with_the_trainer_defaults(city_store, tmp_path):
    cli = tool("train_sr").cli_main(
        sr_args(city_store, tmp_path, "--trainer.logger", "false"))
    assert cli.trainer.global_step == 1 and not cli.trainer.loggers
    assert LearningRateMonitor not in callback_types(cli.trainer)
    assert RichProgressBar in callback_types(cli.trainer)  # the progress bar stays
    assert "val/psnr" in cli.trainer.callback_metrics


def test_colorize_both_flags_with_the_trainer_defaults(city_store, tmp_path):
    cli = tool("train_colorize").cli_main([
        "fit",
        "--config", str(ROOT / "configs/trainer/default.yaml"),
        "--config", str(ROOT / "configs/colorize/quickstart.yaml"),
        "--data.simulate=null", f"--data.sources=[{city_store}]", "--data.crop=[32,128]",
        "--data.crops_per_scan=1", "--data.batch_size=2", "--data.num_workers=0",
        "--data.spec=lab", f"--trainer.default_root_dir={tmp_path}",
        "--trainer.enable_model_summary=false", "--trainer.fast_dev_run=true",
        "--trainer.enable_progress_bar=false", "--trainer.logger=false",
    ])
    assert cli.trainer.global_step >= 1
    assert not {RichProgressBar, LearningRateMonitor} & callback_types(cli.trainer)


def test_only_the_callbacks_a_flag_switched_off_are_left_out():
    entries = [{"class_path": "lightning.pytorch.callbacks.ModelCheckpoint"},
               {"class_path": "lightning.pytorch.callbacks.LearningRateMonitor"},
               {"class_path": "lightning.pytorch.callbacks.TQDMProgressBar"},
               {"class_path": "lidarenh.training.interrupt.CheckpointOnInterrupt"}]
    assert usable_callbacks(entries, None, None) == (entries, [])
    assert usable_callbacks(entries, True, None)[1] == []  # logger None = Lightning's default
    keep, dropped = usable_callbacks(entries, False, False)
    assert keep == [entries[0], entries[3]]
    assert dropped == ["LearningRateMonitor", "TQDMProgressBar"]
