"""A shipped training config on the user's own recording, with one flag (``--data.sources``).

The config's hold-out names recordings the user does not have: they are left out with one
line; with no validation scan left, the run holds out the last scan(s) of each recording
itself and says which, or says in one line that it has none. Real lab scans (OS0-128, 2
scans) copied under a name no config knows, through the real entry points.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from lidarenh.data.manifest import ScanRef
from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
TRAINER = str(ROOT / "configs/trainer/default.yaml")
SR_CONFIG = str(ROOT / "configs/sr/carn_x2_range.yaml")  # holds out city:2 and lab:1
COLOUR_CONFIG = str(ROOT / "configs/colorize/deoldify_small.yaml")  # and weighs the lab bag

TINY = ["--model.net.init_args.features=8"]  # a CARN of 15 K parameters


@pytest.fixture(scope="module")
def mine(tmp_path_factory):
    """The real lab bag copied as ``my_recording`` (a name no shipped config holds out)."""
    out = tmp_path_factory.mktemp("user") / "my_recording"
    shutil.copytree(shared_path("bags/os0-128-lab-2scans"), out)
    return out


def fast(tmp_path: Path, sources: str) -> list[str]:
    """The user's one flag, plus what keeps a test to seconds: no simulated sequence (the
    configs add simulated scans), one step, outputs in `tmp_path`."""
    return [
        f"--data.sources=[{sources}]",
        "--data.simulate=null",
        f"--data.store_dir={tmp_path / 'work'}",
        "--data.num_workers=0",
        "--trainer.max_steps=1",
        "--trainer.limit_val_batches=1",
        "--trainer.log_every_n_steps=1",
        f"--trainer.logger.init_args.save_dir={tmp_path}",
        f"--trainer.default_root_dir={tmp_path}",
        "--trainer.enable_progress_bar=false",
        "--trainer.enable_model_summary=false",
    ]


def test_shipped_sr_config_trains_and_validates_on_my_recording(mine, tmp_path, info_lines):
    cli = tool("train_sr").cli_main(
        ["fit", "--config", TRAINER, "--config", SR_CONFIG, *fast(tmp_path, mine), *TINY]
    )
    assert cli.trainer.global_step == 1
    assert ("hold-out 'os1-128-city-3scans.bag', 'os0-128-lab-2scans' left out: not among "
            "this run's recordings (my_recording)") in info_lines
    assert any("holding out my_recording:1 (the last of each recording" in line
               for line in info_lines), info_lines
    assert cli.datamodule.scans("val") == [(0, ScanRef("00-my_recording", 1))]
    assert cli.datamodule.scans("train") == [(0, ScanRef("00-my_recording", 0))]
    # validation ran on it: the best-checkpoint monitor found val/psnr and saved
    assert "val/psnr" in cli.trainer.callback_metrics
    assert Path(cli.trainer.checkpoint_callback.best_model_path).name.startswith("best-epoch000")


def test_shipped_colour_config_splits_my_recording_the_same_way(mine, tmp_path, info_lines):
    cli = tool("train_colorize").cli_main(
        ["--config", TRAINER, "--config", COLOUR_CONFIG, *fast(tmp_path, mine)], run=False
    )
    cli.datamodule.setup("fit")
    assert [line.split(" left out")[0] for line in info_lines if " left out:" in line] == [
        "hold-out 'os1-128-city-3scans.bag', 'os0-128-lab-2scans'",
        "source_weights 'os0-128-lab-2scans'",
    ]
    assert cli.datamodule.scans("val") == [(0, ScanRef("00-my_recording", 1))]


def test_a_single_scan_recording_says_it_has_no_validation(tmp_path, info_lines):
    one = shared_path("ouster/OS-0-32-U1_v2.2.0_1024x10.pcap")  # 1 scan
    cli = tool("train_sr").cli_main(
        ["--config", TRAINER, "--config", SR_CONFIG, *fast(tmp_path, one)], run=False
    )
    cli.datamodule.setup("fit")
    assert cli.datamodule.scans("val") == [] and len(cli.datamodule.scans("train")) == 1
    said = [line for line in info_lines if "validation" in line]
    assert len(said) == 1 and said[0].startswith("no validation scans: no recording has two")
    assert "--data.holdout='[NAME]'" in said[0]
