"""SRModule: masked losses and metrics, learning on lidar-like images, checkpoints for inference."""

from __future__ import annotations

import math

import lightning as L
import pytest
import torch
from torch.utils.data import DataLoader, Dataset

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError
from lidarenh.nets.carn import CARN, CARNM
from lidarenh.preprocess.degrade import degrade
from lidarenh.training.metrics import masked_gradient_l1, masked_l1, masked_psnr, masked_ssim
from lidarenh.training.sr import SRModule


def lidar_like_range(seed: int, h: int = 16, w: int = 64) -> tuple[torch.Tensor, torch.Tensor]:
    """A range image in normalised units (x 100 m): ground rows, walls and posts, sky holes."""
    g = torch.Generator().manual_seed(seed)
    rows = torch.arange(h, dtype=torch.float32).view(h, 1).expand(h, w)
    cols = torch.arange(w, dtype=torch.float32).view(1, w).expand(h, w)
    ground = 0.02 + 0.3 / (1.0 + rows)  # range falls off towards the lower beams
    wall = 0.15 + 0.05 * torch.sin(cols / 7.0 + float(torch.rand(1, generator=g)) * 6)
    image = torch.where(rows > h // 3, ground.flip(0), wall)
    for _ in range(4):  # posts: near objects with sharp range edges
        c = int(torch.randint(0, w - 3, (1,), generator=g))
        image[:, c : c + 3] = 0.05 + 0.02 * float(torch.rand(1, generator=g))
    mask = torch.ones(h, w, dtype=torch.bool)
    mask[: h // 6, :] = torch.rand(h // 6, w, generator=g) > 0.5  # sky: many no-returns
    return image * mask, mask


class PairDataset(Dataset):
    """SR pairs in the datamodule's batch-dict contract, degraded with DATA's `area`."""

    def __init__(self, n: int, offset: int = 0):
        self.items = []
        for i in range(n):
            hr, mask = lidar_like_range(offset + i)
            lr, lr_mask = degrade(hr[None], mask[None], 2, "area")
            self.items.append({"lr": lr, "hr": hr[None], "lr_mask": lr_mask, "hr_mask": mask[None]})

    def __len__(self):
        return len(self.items)

    def __getitem__(self, i):
        return self.items[i]


class TinyDataModule(L.LightningDataModule):
    def __init__(self):
        super().__init__()
        self.save_hyperparameters()
        self.train, self.val = PairDataset(16), PairDataset(4, offset=100)

    def train_dataloader(self):
        return DataLoader(self.train, batch_size=4, shuffle=True)

    def val_dataloader(self):
        return DataLoader(self.val, batch_size=4)


def test_masked_metrics_ignore_invalid_pixels():
    target = torch.rand(2, 1, 16, 16)
    mask = torch.rand(2, 1, 16, 16) > 0.3
    pred = target.clone()
    pred[~mask] = 5.0  # garbage where the target has no return
    assert masked_l1(pred, target, mask) == 0
    assert masked_gradient_l1(pred, target, mask) == 0
    assert torch.all(masked_psnr(pred, target, mask) > 90)
    assert torch.allclose(masked_ssim(pred, target, mask), torch.ones(2), atol=1e-4)
    # a known error: 0.1 everywhere -> PSNR 20 dB with data range 1
    noisy = target + 0.1
    assert torch.allclose(masked_psnr(noisy, target, mask), torch.full((2,), 20.0), atol=1e-3)


def test_training_beats_bicubic_and_logs_namespaced_metrics(tmp_path):
    torch.manual_seed(0)
    net = CARN(features=16, skip="bicubic")
    model = SRModule(net, optimizer=lambda p: torch.optim.AdamW(p, lr=2e-3), image_panels=1)
    trainer = L.Trainer(
        max_epochs=8,
        default_root_dir=tmp_path,
        logger=L.pytorch.loggers.TensorBoardLogger(tmp_path, name="sr"),
        enable_progress_bar=False,
        enable_model_summary=False,
        log_every_n_steps=1,
    )
    trainer.fit(model, datamodule=TinyDataModule())
    m = trainer.callback_metrics
    for key in ["val/psnr", "val/psnr_bicubic", "val/psnr_nearest", "val/psnr_gain_vs_bicubic",
                "val/ssim", "val/ssim_bicubic", "val/range_mae_m", "val/range_mae_m_bicubic",
                "val/mae_reduction_vs_bicubic", "train/loss"]:
        assert key in m, key
    gain = float(m["val/psnr_gain_vs_bicubic"])
    assert math.isclose(gain, float(m["val/psnr"] - m["val/psnr_bicubic"]), abs_tol=1e-3)
    assert gain > 1.0  # it learned the sharp post edges bicubic blurs
    assert float(m["val/range_mae_m"]) < float(m["val/range_mae_m_bicubic"])

    # the checkpoint carries what inference needs; the rebuilt network gives the same output
    path = tmp_path / "model.ckpt"
    trainer.save_checkpoint(path)
    loaded, info, kind = load_checkpoint(path, expected_kind="sr", scale=2)
    assert kind == "sr" and info["channel"] == "range" and info["scale"] == 2
    assert info["normalization"] == {"channel": "range", "transform": "linear", "scale": 100.0}
    lr = TinyDataModule().val[0]["lr"][None]
    with torch.no_grad():
        assert torch.allclose(loaded(lr), model.eval()(lr), atol=1e-6)

    # fine-tuning: weights-only init of a matching network works, of another shape fails
    tuned = SRModule(CARN(features=16, skip="bicubic"), init_from=str(path))
    with torch.no_grad():
        assert torch.allclose(tuned(lr), loaded(lr), atol=1e-6)
    with pytest.raises(LidarEnhError, match="shape"):
        SRModule(CARN(features=8), init_from=str(path))
    with pytest.raises(LidarEnhError, match="x3"):
        load_checkpoint(path, scale=3)
    with pytest.raises(LidarEnhError, match="'colorize'"):
        load_checkpoint(path, expected_kind="colorize")


def test_load_checkpoint_bad_files(tmp_path):
    with pytest.raises(LidarEnhError, match="no such file"):
        load_checkpoint(tmp_path / "missing.ckpt")
    corrupt = tmp_path / "corrupt.ckpt"
    corrupt.write_bytes(b"PK\x03\x04 this is not a torch file at all" * 10)
    with pytest.raises(LidarEnhError, match="unreadable"):
        load_checkpoint(corrupt)
    foreign = tmp_path / "foreign.ckpt"
    torch.save({"state_dict": CARN(features=8).state_dict()}, foreign)
    with pytest.raises(LidarEnhError, match="without lidarenh metadata"):
        load_checkpoint(foreign)


def test_network_scale_must_match_data_scale():
    with pytest.raises(LidarEnhError, match="upsamples by"):
        SRModule(CARNM(features=8, groups=2, scale=3), scale=2)


def test_beams_degradation_trains_rows_only(tmp_path):
    # `beams` keeps every column: the model upsamples rows x2, columns x1
    net = CARN(features=8, column_scale=1, skip="bicubic")
    model = SRModule(net, degradation="beams")
    hr, mask = lidar_like_range(3)
    lr, lr_mask = degrade(hr[None], mask[None], 2, "beams")
    batch = {"lr": lr[None], "hr": hr[None, None], "lr_mask": lr_mask[None],
             "hr_mask": mask[None, None]}
    assert model(batch["lr"]).shape == batch["hr"].shape
    assert model.training_step(batch, 0) > 0
    with pytest.raises(LidarEnhError, match="rows x columns"):
        SRModule(CARN(features=8), degradation="beams")
