"""A shipped model is rebuilt by its one config and one command: the fastest one,
sr-range-x2-fast (FastSR, 740 parameters, 310 steps), retrained from scratch here and compared
with checkpoints/reference/sr-range-x2-fast.ckpt, weights and held-out PSNR."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint, read_checkpoint
from lidarenh.training.sr_quality import open_scan, score_scan
from tests.conftest import ROOT, shared_path

CONFIG = "configs/models/sr-range-x2-fast.yaml"
REFERENCE = ROOT / "checkpoints" / "reference" / "sr-range-x2-fast.ckpt"
# the test scans of docs/model_zoo.md (never trained on, no choice made on them)
TEST_SCANS = (("bags/os1-128-city-3scans.bag", 2), ("bags/os0-128-lab-2scans", 1))
# float differences between CPUs (threads, SIMD width) and nothing more: the same code on the
# same data retrained this model to a relative L2 distance of 4e-5 from the shipped one
MAX_RELATIVE_L2 = 1e-3
MAX_PSNR_DB = 0.05  # smaller differences are ties


def relative_l2(reference: dict, retrained: dict) -> float:
    """||retrained - reference|| / ||reference|| over every tensor of the two state dicts."""
    assert reference.keys() == retrained.keys()
    diff = sum(float(((retrained[k].double() - reference[k].double()) ** 2).sum())
               for k in reference)
    norm = sum(float((reference[k].double() ** 2).sum()) for k in reference)
    return (diff / norm) ** 0.5


def test_relative_l2_is_zero_for_the_same_weights_and_large_for_a_shift():
    state = read_checkpoint(REFERENCE)["state_dict"]
    assert relative_l2(state, state) == 0.0
    moved = {k: v + 0.01 * v.abs().max() for k, v in state.items()}
    assert relative_l2(state, moved) > MAX_RELATIVE_L2


def held_out_psnr(checkpoint) -> float:
    """Mean PSNR (dB) of the model over the test scans (eval/sr_quality.py's numbers)."""
    net, info, _ = load_checkpoint(checkpoint, expected_kind="sr")
    frames = [open_scan(f"{shared_path(recording)}:{scan}") for recording, scan in TEST_SCANS]
    return float(np.mean([score_scan(net, info, frame)["sr"][0] for frame in frames]))


@pytest.mark.slow
def test_sr_range_x2_fast_retrains_from_its_config_to_the_shipped_model(tmp_path):
    """`python train/sr.py fit --config configs/models/sr-range-x2-fast.yaml` in a fresh
    process (outputs and the prepared store in tmp: 5-10 minutes on 2 busy cores, most of it
    preparing the store), then the retrained last.ckpt against the shipped file."""
    for recording, _ in TEST_SCANS:  # skips without ../shared (the training sources too)
        shared_path(recording)
    out = tmp_path / "runs"
    argv = [sys.executable, "train/sr.py", "fit", "--config", CONFIG,
            f"--data.store_dir={tmp_path / 'store'}", f"--trainer.default_root_dir={out}",
            f"--trainer.logger.init_args.save_dir={out}", "--trainer.enable_progress_bar=false"]
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    run = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=1500)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    last = out / "sr" / "sr-range-x2-fast" / "checkpoints" / "last.ckpt"
    retrained = torch.load(last, map_location="cpu", weights_only=False)
    reference = read_checkpoint(REFERENCE)
    assert retrained["global_step"] == reference["lidarenh"]["global_step"] == 310
    prefix = reference["lidarenh"]["state_prefix"]
    ours = {k: v for k, v in retrained["state_dict"].items() if k.startswith(prefix)}
    distance = relative_l2(reference["state_dict"], ours)
    psnr = (held_out_psnr(last), held_out_psnr(REFERENCE))
    assert abs(psnr[0] - psnr[1]) <= MAX_PSNR_DB, (distance, psnr)
    assert reference["lidarenh"]["trained_by"] == CONFIG  # shipped as made by CONFIG
    assert distance <= MAX_RELATIVE_L2, (distance, psnr)
