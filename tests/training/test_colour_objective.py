"""The downstream-aware objective on the colorizer: frame pairs of colour samples and the term on
the colorized sRGB the sampler detects on (simulated OS0-32 hall scans with ground truth)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.data.colour_pairs import ColourFramePairs, ColourPairs, LuminanceAugment
from lidarenh.data.frame_pairs import recording_poses
from lidarenh.data.store import ScanRef
from lidarenh.errors import ConfigError
from lidarenh.nets.colorizer import Colorizer
from lidarenh.training.colorize import ColorizeModule
from tests.conftest import tool


@pytest.fixture(scope="module")
def colour_hall(hall):
    """The hall store (tests/training/conftest.py), its three scans and their poses."""
    _, store = hall
    stored = store.recordings[0]
    poses, _ = recording_poses(stored)
    return store, [(0, ScanRef(stored.id, i)) for i in range(3)], {(0, stored.id): poses}


def _pairs(colour_hall, **options):
    store, scans, poses = colour_hall
    return ColourFramePairs([store], scans, poses, "lab", **options)


def test_colour_pairs_cut_both_frames_alike_and_match_the_same_surface(colour_hall):
    torch.manual_seed(0)
    ds = _pairs(colour_hall, crop=(16, 128), flip=True, repeats=8)
    assert len(ds) == 16  # first scans 0 and 1 (scan 2 has no next), 8 crops each
    near, far = [], []
    for item in range(len(ds)):
        s = ds[item]
        assert s["luminance_next"].shape == s["luminance"].shape == (1, 16, 128)
        assert s["chroma_next"].shape == (2, 16, 128) and s["mask_next"].dtype == torch.bool
        ok = s["match_valid"][0].numpy()
        if not ok.any():
            continue
        x, y = s["match_xy"][0].numpy()[ok], s["match_xy"][1].numpy()[ok]
        lum_a = s["luminance"][0].numpy()[ok]
        lum_b = s["luminance_next"][0].numpy()
        at_match = lum_b[y.astype(int), np.rint(x).astype(int)]
        near.append(np.abs(lum_a - at_match).mean())
        far.append(np.abs(lum_a - np.random.default_rng(item).permutation(at_match)).mean())
    assert len(near) >= 8
    # the match points at the same surface: L agrees there far better than at a shuffled pixel
    assert np.mean(near) < 0.5 * np.mean(far), (near, far)


def test_colour_pairs_share_the_augmentation_and_the_luminance_channel(colour_hall):
    aug = LuminanceAugment(gain=(0.5, 0.5), gamma=(1.0, 1.0), noise=(0.0, 0.0), fallback_rate=1.0)
    torch.manual_seed(0)
    s = _pairs(colour_hall, augment=aug)[0]
    store, scans, _ = colour_hall
    single = ColourPairs([store], scans, "lab")
    for key, scan in (("luminance", 0), ("luminance_next", 1)):
        fallback = single.fallback_luminance(0, scans[scan][1])[0][..., 0]  # reflectivity L
        np.testing.assert_allclose(s[key][0].numpy(), np.clip(fallback * 0.5, 0, 1), atol=1e-6)


def _batch(colour_hall):
    torch.manual_seed(1)
    ds = _pairs(colour_hall, crop=(16, 128), repeats=2)
    return torch.utils.data.default_collate([ds[i] for i in range(4)])


def _net():
    torch.manual_seed(0)
    return Colorizer(widths=[8, 16, 32, 32], blocks=[1, 1, 1, 1], stem=8)


def test_colour_objective_has_finite_gradients_and_zero_weights_leave_no_term(colour_hall):
    batch = _batch(colour_hall)
    net = _net()
    off = ColorizeModule(net)
    zero = ColorizeModule(net, repeatability_weight=0.0, descriptor_weight=0.0)
    on = ColorizeModule(net, repeatability_weight=1.0, descriptor_weight=0.5,
                        objective={"samples": 32})
    assert off.objective is None and zero.objective is None
    pred = net(batch["luminance"])
    logs: dict = {}
    assert float(zero.objective_loss(batch, pred, logs)) == 0.0 and not logs
    loss = on.objective_loss(batch, pred, logs)
    assert set(logs) == {"train/repeatability", "train/descriptor"} and loss > 0
    loss.backward()
    grads = [p.grad for p in net.parameters() if p.requires_grad]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert sum(float(g.abs().sum()) for g in grads) > 0
    with pytest.raises(ConfigError, match="data.pairs: true"):
        single = {k: v for k, v in batch.items() if not k.endswith("_next")}
        on.objective_loss(single, pred, {})
    with pytest.raises(ConfigError, match=">= 0"):
        ColorizeModule(net, repeatability_weight=-1.0)


def test_train_colorize_fits_on_frame_pairs_with_the_objective(tmp_path):
    cli = tool("train_colorize").cli_main([
        "fit", "--seed_everything=0", "--trainer.accelerator=cpu", "--trainer.logger=false",
        "--trainer.enable_progress_bar=false", "--trainer.enable_model_summary=false",
        "--trainer.fast_dev_run=2", f"--trainer.default_root_dir={tmp_path}",
        "--model.net=lidarenh.nets.colorizer.Colorizer", "--model.net.widths=[8,16,32,32]",
        "--model.net.blocks=[1,1,1,1]", "--model.net.stem=8",
        "--model.repeatability_weight=0.5", "--model.descriptor_weight=0.1",
        "--data.simulate={scene: hall, scans: 4, sensor: os0-32, columns: 512, workers: 1}",
        f"--data.store_dir={tmp_path / 'store'}", "--data.pairs=true", "--data.val_fraction=0.25",
        "--data.crop=[16,128]", "--data.batch_size=2", "--data.num_workers=0",
    ])
    logged = cli.trainer.callback_metrics
    term = logged["train/repeatability"]
    assert torch.isfinite(term) and float(term) > 0
    assert "train/descriptor" in logged and "val/chroma_l1" in logged
