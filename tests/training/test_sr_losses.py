"""SRModule's pixel losses (l1, l2, log_l2) on a real TIERS signal image, and a run that trains
with log_l2 under a real Trainer."""

from __future__ import annotations

import lightning as L
import pytest
import torch

from lidarenh.errors import ConfigError
from lidarenh.io.images import ImageFolder
from lidarenh.nets.carn import CARN, upsample_image
from lidarenh.preprocess.degrade import degrade
from lidarenh.preprocess.normalize import ChannelNorm
from lidarenh.training.metrics import masked_l1, masked_psnr
from lidarenh.training.sr import LOSSES, SRModule, pixel_loss
from tests.conftest import shared_path
from tests.training.test_sr import TinyDataModule


def tiers_crops() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(bicubic SR, HR, HR mask) of four 32 x 256 crops of TIERS image 210 (a validation
    image) in normalised signal units, (4, 1, 32, 256); the last crop has no valid pixel."""
    folder = shared_path("real/tiers-os0-128-signal-png")
    image, valid = ImageFolder({"path": str(folder), "channel": "signal", "scale": 256}).scan(
        210).image("signal")
    hr_mask = torch.from_numpy(valid)[None, None]
    image = torch.from_numpy(image)[None, None] * hr_mask
    lr, _ = degrade(image, hr_mask, 2, "area")
    norm = ChannelNorm.for_channel("signal")
    sr, hr = upsample_image(norm(lr), (2, 2), "bicubic"), norm(image)
    crops = [(slice(0, 32), slice(256 * i, 256 * (i + 1))) for i in range(4)]
    sr, hr, mask = (torch.cat([t[..., r, c] for r, c in crops]) for t in (sr, hr, hr_mask))
    mask[3] = False
    return sr, hr, mask


def test_pixel_losses_are_l1_mse_and_minus_the_mean_psnr():
    sr, hr, mask = tiers_crops()
    assert mask[:3].float().mean() > 0.5  # real returns in the first three crops
    assert torch.isclose(pixel_loss("l1", sr, hr, mask), masked_l1(sr, hr, mask))
    squared = ((sr - hr)[mask.expand_as(sr)] ** 2).mean()
    assert torch.isclose(pixel_loss("l2", sr, hr, mask), squared, rtol=1e-5)
    # log_l2 = mean log10(MSE + 1e-6) over the crops with valid pixels (the empty one is
    # skipped) = -(mean PSNR) / 10 but for the guard (a 41 dB crop's MSE is 8e-5)
    psnr = masked_psnr(sr, hr, mask)[:3]
    assert 20 < float(psnr.mean()) < 45
    mse = ((sr - hr) ** 2 * mask).flatten(1).sum(1)[:3] / mask.flatten(1).sum(1)[:3]
    log_l2 = pixel_loss("log_l2", sr, hr, mask)
    assert torch.isclose(log_l2, torch.log10(mse + 1e-6).mean(), atol=1e-5)
    assert abs(float(log_l2 + psnr.mean() / 10)) < 0.01
    # it weighs each image (almost) equally: halving the noisiest or the cleanest crop's error
    # lowers it by about log10(4) / 3 either way, where l2's drops differ by the MSE ratio
    drops = {}
    for i in (int(mse.argmax()), int(mse.argmin())):
        better = sr.clone()
        better[i] = hr[i] + (sr[i] - hr[i]) / 2
        drops[i] = [float(pixel_loss(k, sr, hr, mask) - pixel_loss(k, better, hr, mask))
                    for k in ("log_l2", "l2")]
    (noisy_log, noisy_l2), (clean_log, clean_l2) = drops.values()
    assert abs(noisy_log - 0.2007) < 0.01 and abs(clean_log - 0.2007) < 0.01
    assert noisy_l2 > 10 * clean_l2


def test_no_valid_pixel_gives_a_zero_loss_with_a_gradient():
    sr, hr, mask = tiers_crops()
    sr = sr[3:].clone().requires_grad_()
    loss = pixel_loss("log_l2", sr, hr[3:], mask[3:])
    loss.backward()
    assert float(loss.detach()) == 0 and sr.grad is not None


def test_unknown_loss_is_one_config_error():
    assert LOSSES == ("l1", "l2", "log_l2")
    with pytest.raises(ConfigError, match="loss must be one of"):
        SRModule(CARN(features=8), loss="psnr")


@pytest.mark.parametrize("loss", ["l2", "log_l2"])
def test_trains_with_the_chosen_loss(tmp_path, loss):
    torch.manual_seed(0)
    model = SRModule(CARN(features=8, skip="bicubic"), loss=loss, image_panels=0,
                     optimizer=lambda p: torch.optim.AdamW(p, lr=2e-3))
    trainer = L.Trainer(max_epochs=4, default_root_dir=tmp_path, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, inference_mode=False)
    data = TinyDataModule()
    before = float(trainer.validate(model, datamodule=data, verbose=False)[0]["val/psnr"])
    trainer.fit(model, datamodule=data)
    m = trainer.callback_metrics
    assert f"train/{loss}" in m and "train/l1" not in m
    assert float(m["val/psnr"]) > before + 3  # it learned with that loss
