"""configs/sr/downstream_scored.yaml under a real Trainer: DownstreamScore logs downstream/*
with the judge's intervals on real BALM scans, the checkpoint the judge chose is kept, and
`lidarenh export` of it puts the figures in model.json's `downstream` field."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
CITY_PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"
CITY_BAG = "bags/os1-128-city-3scans.bag"
BALM = "real/balm-os0-64-70scans"
FIGURES = ("ape_trans_rmse", "ape_trans_mean", "ape_rot_mean", "rpe_trans_rmse",
           "points_per_frame", "repeatability", "ape_lo", "ape_hi", "vs_fps_eq", "vs_fps_eq_lo",
           "vs_fps_eq_hi", "selections", "best_epoch")


@pytest.fixture(scope="module")
def city_store(tmp_path_factory):
    """The 3 real OS1-128 city scans of the pcap as a training store (scan 2 validates)."""
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    out = tmp_path_factory.mktemp("store") / "city"
    return prepare_store([open_ouster(shared_path(CITY_PCAP))], out, progress=False)


@pytest.mark.slow
def test_shipped_config_scores_training_and_export_carries_it(city_store, tmp_path, monkeypatch):
    shared_path(BALM)  # the recording the shipped config scores on
    monkeypatch.chdir(ROOT)  # the config names ../shared relative to the repository
    cli = tool("train_sr").cli_main([
        "fit",
        "--config", "configs/trainer/default.yaml",
        "--config", "configs/sr/quickstart.yaml",
        "--config", "configs/sr/downstream_scored.yaml",
        "--data.simulate=null", f"--data.sources=[{city_store}]",
        "--data.holdout=[OS-1-128_v2.3.0_1024x10_lb_n3.pcap:2]",
        "--data.crop=[32, 128]", "--data.crops_per_scan=4", "--data.batch_size=2",
        "--data.num_workers=0", "--model.net.init_args.features=8",
        "--trainer.max_epochs=2", "--model.scheduler.init_args.T_max=2",
        "--trainer.log_every_n_steps=1",
        f"--trainer.logger.init_args.save_dir={tmp_path}",
        f"--trainer.default_root_dir={tmp_path}",
        "--trainer.enable_model_summary=false", "--trainer.enable_progress_bar=false",
    ])
    trainer = cli.trainer
    assert trainer.current_epoch == 2
    logged = {k.split("/", 1)[1]: float(v) for k, v in trainer.callback_metrics.items()
              if k.startswith("downstream/")}
    assert set(FIGURES) <= set(logged)
    assert math.isfinite(logged["ape_trans_rmse"]) and logged["points_per_frame"] > 0
    assert logged["ape_lo"] <= logged["ape_trans_rmse"] <= logged["ape_hi"]
    assert logged["vs_fps_eq_lo"] <= logged["vs_fps_eq"] <= logged["vs_fps_eq_hi"]
    scorer = next(c for c in trainer.callbacks if type(c).__name__ == "DownstreamScore")
    assert scorer.every_n_epochs == 5 and scorer.spec.path.endswith(BALM)
    assert scorer.judged.frames == 30  # BALM scans 0-29
    # scored once (epoch 0, re-logged at epoch 1): chosen once, and that is the kept checkpoint
    assert logged["selections"] == 1.0 and logged["best_epoch"] == 0.0
    best = next(c for c in trainer.checkpoint_callbacks if c.monitor == "downstream/selections")
    assert Path(best.best_model_path).is_file() and "epoch000" in best.best_model_path

    from lidarenh.cli import main

    out = tmp_path / "exported"
    assert main(["export", best.best_model_path, "--format", "onnx", "--out", str(out),
                 "--check-on", str(shared_path(CITY_BAG)), "--scan", "0"]) == 0
    card = json.loads((out / "model.json").read_text())
    assert set(FIGURES) <= set(card["downstream"])
    for key in FIGURES:
        assert card["downstream"][key] == pytest.approx(logged[key], rel=1e-6), key
    assert card["downstream"]["epoch"] == 0  # scored on the first epoch, re-logged after
