"""Training runs end with an answer (FitSummary) and count real FLOPs per 128 x 1024 frame."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import torch
from torch.utils.flop_counter import FlopCounterMode

from lidarenh.nets.carn import CARN
from lidarenh.training.sr import SRModule
from lidarenh.training.summary import duration, frame_input, metric_table
from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
CITY = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"
CITY_OSF = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf"
LAB = "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf"
NUMBER = r"-?\d+(\.\d+)?(e[-+]?\d+)?"


@pytest.fixture(scope="module")
def city_store(tmp_path_factory):
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    out = tmp_path_factory.mktemp("store") / "city"
    return prepare_store([open_ouster(shared_path(CITY))], out, progress=False)


@pytest.mark.slow
def test_sr_fit_ends_with_checkpoints_metrics_beside_baselines_and_next_commands(
    city_store, tmp_path, capsys
):
    tool("train_sr").cli_main([
        "fit", "--config", str(ROOT / "configs/trainer/default.yaml"),
        "--config", str(ROOT / "configs/sr/quickstart.yaml"),
        "--data.simulate=null", f"--data.sources=[{city_store}]",
        "--data.holdout=[OS-1-128_v2.3.0_1024x10_lb_n3.pcap:2]", "--data.crop=[32, 128]",
        "--data.crops_per_scan=2", "--data.batch_size=2", "--data.num_workers=0",
        "--model.net.init_args.features=8", "--trainer.max_epochs=1",
        "--trainer.limit_train_batches=2", "--trainer.enable_progress_bar=false",
        f"--trainer.logger.init_args.save_dir={tmp_path}", f"--trainer.default_root_dir={tmp_path}",
    ])
    out = capsys.readouterr().out
    lines = out[out.index("Fit finished in"):].splitlines()
    assert re.match(r"Fit finished in \d+ s \(1 epochs, 2 steps\)\.", lines[0])
    best = re.match(r"best checkpoint: (\S+\.ckpt) \(val/psnr (\S+), epoch 0\)", lines[1])
    assert best and Path(best[1]).exists() and "best-epoch000" in best[1]
    last = re.match(r"last checkpoint: (\S+)", lines[2])[1]
    assert last.endswith("last.ckpt") and Path(last).exists()
    assert lines[3].split()[-3:] == ["model", "bicubic", "nearest"]
    psnr = next(line for line in lines if line.split()[0] == "val/psnr").split()
    assert float(psnr[1]) == pytest.approx(float(best[2]), rel=1e-3)
    assert all(re.fullmatch(NUMBER, v) for v in psnr[1:4])
    assert any(line.split()[0] == "val/range_mae_m" for line in lines[4:])
    assert f"lidarenh upsample {best[1]} RECORDING" in out
    assert f"lidarenh export {best[1]} --format onnx" in out
    # the model summary counts one 128 x 1024 frame: x2 CARN's input is 1 x 1 x 64 x 512
    assert "FLOPs: one 128 x 1024 frame (input 1 x 1 x 64 x 512)" in out
    flops = re.search(r"Total FLOPs\S*: (\S+ ?[KMGT]?)", out)
    assert flops and not flops[1].startswith("0")


@pytest.mark.slow
def test_colour_fit_ends_with_the_grey_and_mean_chroma_baselines(tmp_path, capsys):
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    store = prepare_store([open_ouster(shared_path(LAB)), open_ouster(shared_path(CITY_OSF))],
                          tmp_path / "store", progress=False)
    tool("train_colorize").cli_main([
        "fit", "--trainer.accelerator=cpu", "--trainer.logger=false",
        "--trainer.enable_progress_bar=false", "--trainer.enable_model_summary=false",
        f"--trainer.default_root_dir={tmp_path}", "--trainer.max_epochs=1",
        "--trainer.limit_train_batches=1", "--trainer.limit_val_batches=1",
        "--model.net=lidarenh.nets.colorizer.Colorizer", "--model.net.widths=[8,16,32,32]",
        "--model.net.blocks=[1,1,1,1]", "--model.net.stem=8",
        f"--data.sources=[{store}]", "--data.holdout=[OS-1-128_v2.3.0_1024x10_lb_n3.osf]",
        "--data.crop=[32,128]", "--data.batch_size=2", "--data.num_workers=0",
        "--data.crops_per_scan=1",
    ])
    out = capsys.readouterr().out
    summary = out[out.index("Fit finished in"):]
    assert "Total FLOPs" not in out  # --trainer.enable_model_summary=false is kept
    last = re.search(r"last checkpoint: (\S+\.ckpt)", summary)[1]  # Lightning's default one
    assert Path(last).exists()
    header = next(line for line in summary.splitlines() if line.startswith("validation"))
    assert header.split()[-3:] == ["model", "grey", "mean"]
    chroma = next(line for line in summary.splitlines() if line.split()[0] == "val/chroma_l1")
    assert all(re.fullmatch(NUMBER, v) for v in chroma.split()[1:4])
    assert f"lidarenh colorize {last} RECORDING" in summary and f"colorizer: {last}" in summary


def test_frame_input_is_the_network_input_of_one_128_by_1024_frame():
    module = SRModule(CARN(features=8, scale=2), scale=2)
    x = frame_input(module)
    assert tuple(x.shape) == (1, 1, 64, 512)
    assert tuple(module(x).shape) == (1, 1, 128, 1024)
    with FlopCounterMode(display=False) as counter, torch.no_grad():
        module(x)
    assert counter.get_total_flops() > 2 * 64 * 512 * 8  # at least one conv's MACs x 2


def test_metric_table_rows_need_every_baseline():
    metrics = {"val/psnr": 31.2, "val/psnr_bicubic": 29.1, "val/psnr_nearest": 27.0,
               "val/ssim": 0.9, "val/psnr_gain_vs_bicubic": 2.1, "train/loss": 0.3}
    lines = metric_table(metrics, ("bicubic", "nearest"), 3)
    assert lines[0].split()[-3:] == ["model", "bicubic", "nearest"]
    assert lines[1].split() == ["val/psnr", "31.2", "29.1", "27"]
    assert lines[2].strip() == "val/psnr_gain_vs_bicubic 2.1"
    assert len(lines) == 3  # ssim has no baselines, train/ keys are not validation
    assert [duration(s) for s in (42, 185, 7620)] == ["42 s", "3 min 05 s", "2 h 07 min"]
