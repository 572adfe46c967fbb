"""Validation metrics under DDP (2 CPU gloo processes) equal the single-process ones.

Three real city scans are validated once in this process and once by ``train/<kind>.py
validate --trainer.strategy ddp --trainer.devices 2 --trainer.accelerator cpu``: the shards
are 2 and 1 scans, so a mean of per-rank means, or a padded shard that repeats a scan (what
Lightning's own sampler does), would differ.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from lightning.pytorch.callbacks import Callback

from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
CITY_PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"
LAB_OSF = "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf"


class DumpMetrics(Callback):
    """Writes ``<path>.rank<r>.json``: the validation batches this rank ran, and on rank 0
    every logged metric (callback_metrics after the epoch's hooks)."""

    def __init__(self, path: str):
        self.path = path
        self.batches = 0

    def on_validation_batch_end(self, trainer, *args, **kwargs) -> None:
        self.batches += 1

    def on_validation_end(self, trainer, pl_module) -> None:
        metrics = {k: float(v) for k, v in trainer.callback_metrics.items()}
        out = {"batches": self.batches, "metrics": metrics if trainer.is_global_zero else {}}
        Path(f"{self.path}.rank{trainer.global_rank}.json").write_text(json.dumps(out))


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """The 3 city scans (validation) and the 2 lab scans (training, for the mean chroma)."""
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    out = tmp_path_factory.mktemp("store") / "citylab"
    paths = [shared_path(CITY_PCAP), shared_path(LAB_OSF)]
    return prepare_store([open_ouster(p) for p in paths], out, progress=False)


# kind -> (model config, its arguments, metrics that must be there)
CASES = {
    "sr": ("configs/sr/quickstart.yaml",
           ["--data.val_batch_size=1", "--model.net.init_args.features=8"],
           {"val/psnr", "val/range_mae_m", "val/ssim"}),
    "colorize": ("configs/colorize/quickstart.yaml", ["--data.batch_size=1"],
                 {"val/chroma_l1", "val/colourfulness", "val/roughness_noise"}),
}


def validate_args(kind: str, store: Path, run_dir: Path, dump: Path, *extra: str) -> list[str]:
    """`validate` of a seeded (seed_everything 0) untrained model on the 3 city scans, one a
    batch."""
    callback = {"class_path": f"{__name__}.DumpMetrics", "init_args": {"path": str(dump)}}
    return [
        "validate",
        "--config", str(ROOT / "configs/trainer/default.yaml"),
        "--config", str(ROOT / CASES[kind][0]),
        "--data.simulate=null", f"--data.sources=[{store}]",
        "--data.holdout=[OS-1-128_v2.3.0_1024x10_lb_n3.pcap]", "--data.num_workers=0",
        *CASES[kind][1],
        f"--trainer.logger.init_args.save_dir={run_dir}", f"--trainer.default_root_dir={run_dir}",
        "--trainer.enable_model_summary=false", "--trainer.enable_progress_bar=false",
        f"--trainer.callbacks+={json.dumps(callback)}",
        *extra,
    ]


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(CASES))
def test_val_metrics_under_two_gloo_processes_equal_one_process(kind, store, tmp_path):
    assert __name__ == "tests.training.test_ddp_metrics"  # the child imports DumpMetrics by it
    alone = tmp_path / "alone"
    tool(f"train_{kind}").cli_main(validate_args(kind, store, tmp_path / "a", alone))
    single = json.loads(Path(f"{alone}.rank0.json").read_text())
    assert single["batches"] == 3

    ddp = tmp_path / "ddp"
    args = validate_args(kind, store, tmp_path / "b", ddp, "--trainer.strategy=ddp",
                         "--trainer.devices=2", "--trainer.accelerator=cpu")
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, str(ROOT / "train" / f"{kind}.py"), *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert "distributed_backend=gloo" in out and "Starting with 2 processes" in out
    ranks = [json.loads(Path(f"{ddp}.rank{r}.json").read_text()) for r in (0, 1)]
    got, want = ranks[0]["metrics"], single["metrics"]
    assert CASES[kind][2] <= set(want)
    assert set(got) == set(want)
    for key in (*sorted(CASES[kind][2]), *sorted(want)):
        torch.testing.assert_close(got[key], want[key], rtol=1e-5, atol=1e-7,
                                   msg=f"{key}: {got[key]} under DDP, {want[key]} alone")
    assert sorted(r["batches"] for r in ranks) == [1, 2]  # each scan once, uneven shards
    assert "sync_dist=True" not in out  # Lightning's per-key warning about unsynced logs
