"""SR distillation: the student's loss is the stated blend of the ground truth's and the
reference teacher's, on real TIERS signal crops; the teacher is frozen and not saved with the
student; a teacher of another channel is refused in one sentence."""

from __future__ import annotations

import pytest
import torch

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.nets.fast_sr import FastSR
from lidarenh.preprocess.degrade import degrade
from lidarenh.training.sr import SRModule, pixel_loss
from tests.conftest import ROOT
from tests.training.test_sr_losses import tiers_crops

REFERENCE = ROOT / "checkpoints" / "reference"


def student(weight: float) -> SRModule:
    torch.manual_seed(0)
    net = FastSR(features=8, blocks=1, groups=2, skip="bilinear")
    return SRModule(net, channel="signal", teacher=str(REFERENCE / "sr-signal-x2.ckpt"),
                    teacher_weight=weight)


def batch() -> dict:
    _, hr, mask = tiers_crops()
    lr, lr_mask = degrade(hr * mask, mask, 2, "area")
    return {"lr": lr, "hr": hr, "lr_mask": lr_mask, "hr_mask": mask}


@pytest.mark.parametrize("weight", [0.5, 1.0])
def test_loss_blends_ground_truth_and_teacher(weight):
    module, data = student(weight), batch()
    teacher = module._teacher[0]
    taught = teacher(data["lr"])
    assert not taught.requires_grad and not any(p.requires_grad for p in teacher.net.parameters())
    with torch.no_grad():
        sr = module(data["lr"])
        truth = pixel_loss("l1", sr, data["hr"], data["hr_mask"])
        from_teacher = pixel_loss("l1", sr, taught, data["hr_mask"])
        loss = module.training_step(data, 0)
    assert float(from_teacher) > 0.01 and abs(float(truth - from_teacher)) > 1e-3
    expected = (1 - weight) * truth + weight * from_teacher
    assert torch.isclose(loss, expected, rtol=1e-5)
    assert not any(k.startswith("_teacher") or "teacher" in k for k in module.state_dict())


def test_teacher_of_another_channel_or_weight_is_refused():
    with pytest.raises(LidarEnhError, match="sr-range-x2.ckpt.*teacher SR model with channel "
                                            "'signal'"):
        SRModule(FastSR(features=8, blocks=1), channel="signal",
                 teacher=str(REFERENCE / "sr-range-x2.ckpt"))
    with pytest.raises(ConfigError, match="teacher_weight must lie in"):
        SRModule(FastSR(features=8, blocks=1), channel="signal",
                 teacher=str(REFERENCE / "sr-signal-x2.ckpt"), teacher_weight=0.0)
