"""Export of a checkpoint written by a real Trainer run (train/sr.py), not a hand-made one."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.export import PARITY_TOLERANCE, export_checkpoint, exportable, model_input
from lidarenh.runtime import ExportedModel, ExportedSuperResolver
from lidarenh.sampling.enhance import load_super_resolver
from tests.conftest import ROOT, tool
from tests.data.conftest import SyntheticRecording

pytestmark = pytest.mark.slow  # a training run (~12 s on 2 cores) and three exports


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """(last.ckpt, best.ckpt, the recording) of 2 training steps of an 8-feature CARN x2 on a
    prepared store of 4 synthetic OS1-32 scans (scan 3 held out for validation)."""
    from lidarenh.data.store import prepare_store

    root = tmp_path_factory.mktemp("trained")
    recording = SyntheticRecording(root / "synthetic.bag", n=4, model="os1-32", columns=512)
    store = prepare_store([recording], root / "store", progress=False)
    run = root / "run"
    tool("train_sr").cli_main([
        "fit",
        "--config", str(ROOT / "configs/trainer/default.yaml"),
        "--config", str(ROOT / "configs/sr/quickstart.yaml"),
        "--data.simulate=null", f"--data.sources=[{store}]",
        "--data.holdout=[synthetic.bag:3]", "--data.crop=[16, 64]", "--data.crops_per_scan=2",
        "--data.batch_size=3", "--data.num_workers=0", "--model.net.init_args.features=8",
        "--trainer.max_steps=2", "--trainer.enable_model_summary=false",
        f"--trainer.logger.init_args.save_dir={run}", f"--trainer.default_root_dir={run}",
    ])
    folder = run / "sr" / "quickstart" / "checkpoints"
    (best,) = folder.glob("best-*.ckpt")
    return folder / "last.ckpt", best, recording


def test_the_card_carries_what_the_trainer_saved(trained, tmp_path):
    _, best, _ = trained
    ckpt = torch.load(best, weights_only=True, map_location="cpu")
    result = export_checkpoint(best, "onnx", tmp_path / "onnx")
    card = result.card
    assert card["training"]["global_step"] == ckpt["global_step"] == 2
    assert card["training"]["epoch"] == ckpt["epoch"]
    # the validation-PSNR ModelCheckpoint's own state, as Lightning wrote it
    (state,) = [s for k, s in ckpt["callbacks"].items() if "val/psnr" in k]
    assert card["metrics"]["best/val/psnr"] == pytest.approx(float(state["best_model_score"]))
    assert 5.0 < card["metrics"]["best/val/psnr"] < 80.0  # dB, a real number from a real run
    assert card["scale"] == 2 and card["channel"] == "range"
    assert card["normalization"] == ckpt["lidarenh"]["normalization"]
    assert card["parity"]["max_abs_diff"] <= PARITY_TOLERANCE


def test_last_ckpt_carries_the_best_score(trained, tmp_path):
    """configs/trainer/default.yaml lists the val/psnr checkpoint before the one that writes
    last.ckpt, so last.ckpt (what most users export) already holds that epoch's best score."""
    last, best, _ = trained
    best_state = torch.load(best, weights_only=True, map_location="cpu")["callbacks"]
    (state,) = [s for k, s in best_state.items() if "val/psnr" in k]
    card = export_checkpoint(last, "torchscript", tmp_path / "ts").card
    assert card["metrics"]["best/val/psnr"] == pytest.approx(float(state["best_model_score"]))


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_exported_trained_weights_equal_the_eager_network(trained, tmp_path, fmt):
    last, _, recording = trained
    result = export_checkpoint(last, fmt, tmp_path / fmt)  # parity checked on a simulated scan
    net, info, _ = load_checkpoint(last)
    module, multiple = exportable(net, "sr")
    frame = recording[3]  # the held-out scan
    x = model_input(frame, "sr", info, multiple)
    assert tuple(x.shape) == (1, 1, 32, 512)
    with torch.no_grad():
        eager = module(x).numpy()
    ours = ExportedModel(result.out)(x.numpy())
    assert ours.shape == (1, 1, 64, 1024)
    assert np.abs(ours - eager).max() <= PARITY_TOLERANCE
    # metres in, metres out: the exported runtime against the eager one on the same scan
    valid = frame.range > 0
    metres = ExportedSuperResolver(result.out)(frame.range, valid)
    eager_metres = load_super_resolver(last)(frame.range, valid)
    assert metres.shape == eager_metres.shape == (64, 1024)
    scale_m = info["normalization"]["scale"]  # normalised units -> metres
    assert np.abs(metres - eager_metres).max() <= PARITY_TOLERANCE * scale_m
