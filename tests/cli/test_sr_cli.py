"""train/sr.py end to end on real scans, resume, DDP, SIGTERM; `lidarenh upsample`."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from lightning.pytorch.callbacks import Callback

from lidarenh.checkpoint import read_checkpoint
from lidarenh.nets.carn import CARN, CARNM
from lidarenh.nets.tiled import upsample_wrapped
from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
CITY_PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"


def load_train_sr():
    return tool("train_sr")


@pytest.fixture(scope="module")
def city_store(tmp_path_factory):
    """A prepared store of the 3 real OS1-128 city scans (scan 2 is validation)."""
    path = shared_path(CITY_PCAP)
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    out = tmp_path_factory.mktemp("store") / "city"
    return prepare_store([open_ouster(path)], out, progress=False)


def train_args(store: Path, run_dir: Path, *extra: str) -> list[str]:
    """A tiny CARN on the city store: 2 training scans x 4 crops of 32 x 128, batch 2."""
    return [
        "--config", str(ROOT / "configs/trainer/default.yaml"),
        "--config", str(ROOT / "configs/sr/quickstart.yaml"),
        "--data.simulate=null",
        f"--data.sources=[{store}]",
        "--data.holdout=[OS-1-128_v2.3.0_1024x10_lb_n3.pcap:2]",
        "--data.crop=[32, 128]",
        "--data.crops_per_scan=4",
        "--data.batch_size=2",
        "--data.num_workers=0",
        "--model.net.init_args.features=8",
        f"--trainer.logger.init_args.save_dir={run_dir}",
        f"--trainer.default_root_dir={run_dir}",
        "--trainer.enable_model_summary=false",
        *extra,
    ]


def test_fast_dev_run_real_scans(city_store, tmp_path):
    cli = load_train_sr().cli_main(
        ["fit", *train_args(city_store, tmp_path, "--trainer.fast_dev_run=true")]
    )
    assert cli.trainer.global_step == 1
    # links: the datamodule's scale, channel and normalisation reached the model and network
    assert cli.model.hparams.normalization == cli.datamodule.normalization
    assert cli.model.net.scale == cli.datamodule.scale == 2
    assert "val/psnr_gain_vs_bicubic" in cli.trainer.callback_metrics


@pytest.mark.slow
def test_resume_from_last_continues_step_count(city_store, tmp_path):
    train = load_train_sr()
    args = train_args(city_store, tmp_path, "--trainer.max_steps=3")
    train.cli_main(["fit", *args])
    run = tmp_path / "sr" / "quickstart"
    last = run / "checkpoints" / "last.ckpt"
    assert read_checkpoint(last)["global_step"] == 3
    assert (run / "config.yaml").is_file()  # the resolved config beside the outputs
    steps = resume_counting_steps(train_args(city_store, tmp_path, "--trainer.max_steps=5"))
    assert steps == [4, 5]  # 3 restored, 2 new: not 1..5 from scratch


class StepCounter(Callback):
    def __init__(self):
        self.steps = []

    def on_train_batch_end(self, trainer, *args):
        self.steps.append(trainer.global_step)


def resume_counting_steps(args: list[str]) -> list[int]:
    """`fit --ckpt_path last` as the CLI runs it; returns the global steps this run took."""
    cli = load_train_sr().cli_main(args, run=False)
    counter = StepCounter()
    cli.trainer.callbacks.append(counter)
    cli.trainer.fit(cli.model, datamodule=cli.datamodule, ckpt_path="last")
    return counter.steps


def run_train(args: list[str], **kwargs) -> subprocess.Popen:
    # PYTHONPATH: the run can load test callbacks (tests.cli.step_gate)
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1", PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, str(ROOT / "train" / "sr.py"), "fit", *args],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, **kwargs)


@pytest.mark.slow
def test_ddp_two_cpu_processes_shard_the_data(city_store, tmp_path):
    # 2 training scans x 4 crops = 8 samples, batch 2: 4 steps alone, 2 per rank when sharded
    args = train_args(city_store, tmp_path, "--trainer.max_epochs=1", "--trainer.strategy=ddp",
                      "--trainer.devices=2", "--trainer.accelerator=cpu")
    proc = run_train(args)
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, out[-3000:]
    ckpt = read_checkpoint(tmp_path / "sr" / "quickstart" / "checkpoints" / "last.ckpt")
    assert ckpt["global_step"] == 2, out[-2000:]
    assert "distributed_backend=gloo" in out and "Starting with 2 processes" in out


def wait_for_file(proc: subprocess.Popen, path: Path, timeout_s: float) -> None:
    """Block until the run writes `path`; fail with its output if it exits first."""
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        assert proc.poll() is None, proc.communicate()[0][-3000:]
        assert time.monotonic() < deadline, f"no {path.name} after {timeout_s} s"
        time.sleep(0.1)


@pytest.mark.slow
def test_sigterm_mid_epoch_leaves_resumable_checkpoint(city_store, tmp_path):
    # one long epoch (2 scans x 400 crops, batch 2 = 400 steps); StepGate holds the run after
    # step 5 until the SIGTERM has arrived, so the kill lands mid-epoch at exactly step 5
    flag = tmp_path / "step.flag"
    gate = json.dumps({"class_path": "tests.cli.step_gate.StepGate",
                       "init_args": {"flag": str(flag), "at_step": 5}})
    args = train_args(city_store, tmp_path, "--trainer.max_epochs=1",
                      "--data.crops_per_scan=400", f"--trainer.callbacks+={gate}")
    proc = run_train(args)
    wait_for_file(proc, flag, timeout_s=300)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    last = tmp_path / "sr" / "quickstart" / "checkpoints" / "last.ckpt"
    assert last.is_file(), out[-3000:]
    step = read_checkpoint(last)["global_step"]
    assert step == int(flag.read_text()) == 5, out[-2000:]
    more = [f"--trainer.max_steps={step + 2}", "--data.crops_per_scan=400"]
    steps = resume_counting_steps(train_args(city_store, tmp_path, *more))
    assert steps == [step + 1, step + 2]


@pytest.mark.parametrize("cls", [CARN, CARNM])
def test_tiled_equals_untiled_and_wraps_in_azimuth(cls):
    torch.manual_seed(0)
    net = cls(features=8, groups=2, skip="bicubic").eval()
    image = torch.rand(1, 1, 16, 96)
    with torch.no_grad():
        whole = upsample_wrapped(net, image, 2)
        tiled = upsample_wrapped(net, image, 2, tile_columns=20)
        # wrap-around: rolling the input by 30 columns rolls the output by 60, no seam
        rolled = upsample_wrapped(net, image.roll(30, dims=-1), 2, tile_columns=32)
    assert whole.shape == (1, 1, 32, 192)
    assert torch.allclose(tiled, whole, atol=1e-5)
    assert torch.allclose(rolled, whole.roll(60, dims=-1), atol=1e-5)


def upsample_cli(*argv: str) -> int:
    from lidarenh.cli import main

    return main(["upsample", *argv])


@pytest.fixture(scope="module")
def trained_ckpt(city_store, tmp_path_factory):
    """last.ckpt of a one-step range run on the city store."""
    run = tmp_path_factory.mktemp("run")
    load_train_sr().cli_main(["fit", *train_args(city_store, run, "--trainer.max_steps=1")])
    return run / "sr" / "quickstart" / "checkpoints" / "last.ckpt"


@pytest.mark.slow
def test_upsample_writes_full_scans(trained_ckpt, tmp_path, data_path):
    pcap = data_path(CITY_PCAP)
    out = tmp_path / "out"
    assert upsample_cli(str(trained_ckpt), str(pcap), "--out", str(out), "--scan", "1") == 0
    sr = np.load(out / "OS-1-128_v2_00001_range_x2.npy")
    assert sr.shape == (256, 2048) and sr.dtype == np.float32
    assert 0.5 < np.median(sr[sr > 0]) < 80  # metres
    import cv2

    png = cv2.imread(str(out / "OS-1-128_v2_00001_range_x2.png"), cv2.IMREAD_UNCHANGED)
    assert png.dtype == np.uint16 and png.shape == sr.shape
    assert np.allclose(png * 0.004, sr, atol=0.0021)


@pytest.mark.slow
def test_upsample_bad_input_exit_2(trained_ckpt, tmp_path, data_path, capsys):
    pcap = str(data_path(CITY_PCAP))
    out = str(tmp_path / "out")
    assert upsample_cli(str(tmp_path / "missing.ckpt"), pcap, "--out", out) == 2
    corrupt = tmp_path / "corrupt.ckpt"
    corrupt.write_bytes(b"\x80\x04not a checkpoint")
    assert upsample_cli(str(corrupt), pcap, "--out", out) == 2
    assert upsample_cli(str(trained_ckpt), pcap, "--out", out, "--scale", "3") == 2
    # the range model on a recording is fine, a signal model on a no-signal recording is not
    ckpt = torch.load(trained_ckpt, weights_only=True)
    ckpt["lidarenh"]["channel"] = "signal"
    ckpt["lidarenh"]["normalization"] = {"channel": "signal", "transform": "log1p",
                                         "scale": 8192.0}
    signal_ckpt = tmp_path / "signal.ckpt"
    torch.save(ckpt, signal_ckpt)
    assert upsample_cli(str(signal_ckpt), pcap, "--out", out, "--scan", "0") == 2
    err = capsys.readouterr().err
    assert "signal" in err and "absent" in err


@pytest.mark.slow
def test_sr_quality_reports_sr_bicubic_nearest(trained_ckpt, data_path, capsys):
    module = tool("sr_quality")
    assert module.main([str(trained_ckpt), f"{data_path(CITY_PCAP)}:2"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if "bicubic" in line]
    # bicubic on the held-out city scan: the baseline the SR quality claims are against
    psnr = float(next(r for r in rows if r[0].endswith(":2"))[2])
    assert 27.5 < psnr < 28.5
