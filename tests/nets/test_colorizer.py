"""Colorizer and patch critic: shapes at lidar resolutions, spectral norm, export parity."""

from __future__ import annotations

from dataclasses import asdict

import pytest
import torch

from lidarenh.nets.colorizer import (
    Colorizer,
    ColorizerConfig,
    SelfAttention,
    has_spectral_norm,
    remove_spectral_norm,
)
from lidarenh.nets.critic import PatchCritic


@pytest.fixture(scope="module")
def tiny():
    torch.manual_seed(0)
    return Colorizer.from_preset("tiny")


@pytest.mark.parametrize("hw", [(128, 1024), (256, 2048), (40, 300)])
def test_shapes_at_lidar_resolutions(tiny, hw):
    x = torch.rand(1, 1, *hw)
    with torch.no_grad():
        chroma = tiny.eval()(x)
    assert chroma.shape == (1, 2, *hw)
    assert chroma.abs().max() <= 1
    lab = tiny.lab(x)
    assert lab.shape == (1, 3, *hw) and torch.equal(lab[:, :1], x)  # luminance kept exactly


def test_one_attention_layer_at_one_eighth(tiny):
    seen = []
    hooks = [m.register_forward_hook(lambda m, i, o: seen.append(o.shape[-2:]))
             for m in tiny.modules() if isinstance(m, SelfAttention)]
    with torch.no_grad():
        tiny.eval()(torch.rand(1, 1, 128, 1024))
    for h in hooks:
        h.remove()
    assert seen == [torch.Size([16, 128])]


def test_spectral_norm_present_and_removable_with_identical_outputs():
    torch.manual_seed(1)
    model = Colorizer.from_preset("tiny")
    assert has_spectral_norm(model)
    # A few training steps so the power-iteration vectors and batch-norm stats are non-trivial.
    opt = torch.optim.Adam(model.parameters(), 1e-3)
    for _ in range(3):
        loss = model(torch.rand(2, 1, 32, 128)).abs().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    model.eval()
    x = torch.rand(2, 1, 64, 256)
    with torch.no_grad():
        before = model(x)
    remove_spectral_norm(model)
    assert not has_spectral_norm(model)
    assert not model.training
    with torch.no_grad():
        after = model(x)
    assert torch.allclose(before, after, atol=1e-6)
    names = set(model.state_dict())
    assert not any("parametrizations" in n for n in names)


def test_learns_a_chroma_pattern():
    """Smoke training: the network fits chroma that is a function of luminance."""
    torch.manual_seed(0)
    model = Colorizer.from_preset("tiny")
    lum = torch.rand(4, 1, 32, 128)
    target = torch.cat([lum - 0.5, 0.5 - lum], dim=1)
    opt = torch.optim.Adam(model.parameters(), 3e-3)
    first = None
    for _ in range(40):
        loss = (model(lum) - target).abs().mean()
        first = first if first is not None else loss.item()
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert loss.item() < 0.5 * first


def test_config_fields_and_errors():
    model = Colorizer(widths=[8, 16, 16], blocks=[1, 1, 1], stem=8, spectral=False)
    expected = asdict(ColorizerConfig(widths=(8, 16, 16), blocks=(1, 1, 1), stem=8, spectral=False))
    for key in ("chroma_gain", "input_chroma"):  # unset: left out, as older ones
        del expected[key]
    assert model.config == {k: list(v) if isinstance(v, tuple) else v for k, v in expected.items()}
    rebuilt = Colorizer(**model.config)
    assert rebuilt.config == model.config
    assert not has_spectral_norm(model)
    with pytest.raises(ValueError, match="widths and blocks"):
        Colorizer(widths=(8, 16, 32), blocks=(1, 1))
    with pytest.raises(ValueError, match="expected"):
        Colorizer.from_preset("tiny")(torch.rand(1, 3, 32, 32))


@pytest.mark.parametrize("hw", [(128, 1024), (64, 256)])
def test_critic_patch_map(hw):
    critic = PatchCritic(width=8, n_down=3)
    assert has_spectral_norm(critic)
    out = critic(torch.rand(2, 3, *hw))
    assert out.shape == (2, 1, hw[0] // 8, hw[1] // 8)
