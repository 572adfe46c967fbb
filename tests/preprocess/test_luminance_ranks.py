"""The "luminance_rank" network input: each return's rank of L within its image, made before
the network (lidarenh.preprocess.colour_input.luminance_ranks)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.nets.colorizer import Colorizer
from lidarenh.preprocess.colour import SPECS, pseudo_colour, rank_contrast
from lidarenh.preprocess.colour_input import RANK_FLOOR, luminance_ranks
from lidarenh.preprocess.paper import preprocess_signal


def _real_luminance(shared):
    """(H, W) the lab bag's signal as the sampler sees it (uint8 / 255), and the frame."""
    from lidarenh.io.sources import open_recording

    frame = open_recording(shared("bags/os0-128-lab-2scans"))[0]
    image = preprocess_signal(frame.signal, frame.valid)
    return image.astype(np.float32) / 255.0, frame


def test_ranks_are_the_scans_percentile_ranks(data_path):
    lum, _ = _real_luminance(data_path)
    ranks = luminance_ranks(lum)
    lit = lum > 0
    assert ranks.dtype == np.float32 and ranks.shape == lum.shape
    assert (ranks[~lit] == 0).all() and (ranks[lit] >= RANK_FLOOR).all()
    # the same ranks as the colour target's rank_contrast, on [RANK_FLOOR, 1] instead of [-1, 1]
    expected = rank_contrast(lum, lit)[lit]
    got = 2 * (ranks[lit] - RANK_FLOOR) / (1 - RANK_FLOOR) - 1
    assert np.abs(got - expected).max() < 1e-5
    assert abs(float(np.mean(got))) < 0.02  # ranks are spread evenly


def test_ranks_ignore_any_increasing_change_of_the_levels(data_path):
    lum, _ = _real_luminance(data_path)
    levels = np.rint(lum * 255).astype(int)
    used = np.unique(levels[levels > 0])
    # another exposure: the same levels in the same order, packed at the top of the 8 bits
    table = np.zeros(256, np.float32)
    table[used] = (256 - used.size + np.arange(used.size)) / 255
    other = table[levels]
    assert not np.allclose(other, lum)
    assert np.array_equal(luminance_ranks(other), luminance_ranks(lum))
    darker = np.where(levels > 0, np.maximum(levels // 4, 1) / 255, 0.0).astype(np.float32)
    # merging levels (a quarter of the gain on 8 bits) changes ranks only where levels merged
    assert not np.array_equal(luminance_ranks(darker), luminance_ranks(lum))


def test_a_luminance_rank_colorizer_sees_the_ranks_and_ignores_gain(data_path):
    _, frame = _real_luminance(data_path)
    pc = pseudo_colour(frame, SPECS["lab2-rank"])
    seen = pc.net_input[0].numpy()
    assert np.array_equal(seen, luminance_ranks(pc.luminance[0].numpy()))
    torch.manual_seed(0)
    net = Colorizer.from_preset("tiny").eval()
    lum = pc.luminance[0].numpy()[:64, :256]
    darker = np.where(lum > 0, np.maximum(np.rint(lum * 0.5 * 255), 1) / 255, 0.0)
    same_levels = np.unique(lum).size == np.unique(darker).size
    with torch.inference_mode():
        out = net(torch.from_numpy(luminance_ranks(lum))[None, None])
        out_dark = net(torch.from_numpy(luminance_ranks(darker))[None, None])
    if same_levels:  # halving merges no level: the ranks and so the output are the same
        assert torch.equal(out, out_dark)
    assert "rank_input" not in Colorizer.from_preset("tiny").config  # the network ranks nothing


@pytest.mark.slow
def test_an_exported_luminance_rank_colorizer_is_fed_the_ranks_by_the_runtime(data_path,
                                                                               tmp_path):
    """The graph takes L and its ranks (2 channels); the runtime makes the ranks from the
    sampler's image as the in-process colorizer does."""
    from lidarenh.export import export_checkpoint
    from lidarenh.io.sources import open_recording
    from lidarenh.runtime import ExportedColorizer
    from lidarenh.sampling.enhance import load_colorizer
    from tests.export.models import colorize_checkpoint

    lab = data_path("bags/os0-128-lab-2scans")
    ckpt = colorize_checkpoint(tmp_path / "ranked.ckpt", seed=2, spec="lab2-rank")
    result = export_checkpoint(ckpt, "onnx", tmp_path / "onnx", check_on=lab)
    assert result.card["input"]["shape"][1] == 2
    exported, local = ExportedColorizer(result.out), load_colorizer(ckpt)
    assert exported.spec.net_input == local.spec.net_input == "luminance_rank"
    frame = open_recording(lab)[1]
    image = preprocess_signal(frame.signal, frame.valid)
    a, b = exported(image), local(image)
    assert a.shape == b.shape == (*image.shape, 3)
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 1
