"""degrade(): hand-computed values, shapes for every mode and scale, masks, module = function."""

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lidarenh.errors import ConfigError
from lidarenh.preprocess.degrade import Degrade, crop_to_multiple, degrade, scale_factors

HR = torch.tensor(
    [
        [1.0, 3.0, 10.0, 0.0],
        [5.0, 7.0, 0.0, 0.0],
        [2.0, 0.0, 4.0, 4.0],
        [0.0, 0.0, 8.0, 0.0],
    ]
)
MASK = HR > 0


def test_area_masked_mean_hand_computed():
    lr, lr_mask = degrade(HR, MASK, 2, "area")
    # blocks: [1,3,5,7] all valid -> 4; [10] 1 of 4 valid -> below half -> invalid;
    # [2] 1 of 4 -> invalid; [4,4,8] 3 of 4 -> mean 16/3.
    assert lr_mask.tolist() == [[True, False], [False, True]]
    torch.testing.assert_close(lr, torch.tensor([[4.0, 0.0], [0.0, 16.0 / 3.0]]))


def test_area_any_valid_pixel_with_zero_fraction():
    lr, lr_mask = degrade(HR, MASK, 2, "area", min_valid_fraction=0.0)
    assert lr_mask.all()
    torch.testing.assert_close(lr, torch.tensor([[4.0, 10.0], [2.0, 16.0 / 3.0]]))


def test_area_ignores_values_under_the_mask():
    # an invalid pixel holding garbage must not leak into the mean
    hr = HR.clone()
    hr[0, 3] = 1e6
    lr, _ = degrade(hr, MASK, 2, "area", min_valid_fraction=0.0)
    assert lr[0, 1] == 10.0


def test_beams_keeps_every_kth_row():
    lr, lr_mask = degrade(HR, MASK, 2, "beams")
    torch.testing.assert_close(lr, HR[[0, 2]])
    assert lr_mask.tolist() == MASK[[0, 2]].tolist()


def test_both_decimates_rows_and_columns():
    lr, lr_mask = degrade(HR, MASK, 2, "both")
    torch.testing.assert_close(lr, torch.tensor([[1.0, 10.0], [2.0, 4.0]]))
    assert lr_mask.all()


def test_scale_3_area():
    hr = torch.arange(36.0).reshape(6, 6) + 1
    lr, lr_mask = degrade(hr, hr > 0, 3, "area")
    # top-left 3x3 block of 1..: rows [1,2,3],[7,8,9],[13,14,15] -> mean 8
    assert lr[0, 0] == 8.0 and lr_mask.all() and lr.shape == (2, 2)


@pytest.mark.parametrize("mode", ["area", "beams", "both"])
@pytest.mark.parametrize("scale", [2, 3, 4])
def test_shapes_batched(mode, scale):
    hr = torch.rand(2, 1, 12 * scale, 24 * scale)
    mask = hr > 0.2
    lr, lr_mask = degrade(hr, mask, scale, mode)
    fy, fx = scale_factors(mode, scale)
    assert lr.shape == (2, 1, 12 * scale // fy, 24 * scale // fx) == lr_mask.shape
    assert lr_mask.dtype == torch.bool
    assert (lr[~lr_mask] == 0).all()
    assert torch.equal(Degrade(scale, mode)(hr, mask)[0], lr)


def test_batch_items_are_independent():
    hr = torch.rand(3, 1, 8, 8)
    mask = hr > 0.3
    lr, _ = degrade(hr, mask, 2, "area")
    for i in range(3):
        torch.testing.assert_close(lr[i], degrade(hr[i], mask[i], 2, "area")[0])


def test_exceptions():
    with pytest.raises(ConfigError):
        degrade(HR, MASK, 5, "area")
    with pytest.raises(ConfigError):
        degrade(HR, MASK, 2, "bicubic")
    with pytest.raises(ValueError, match="multiple"):
        degrade(HR, MASK, 3, "area")
    with pytest.raises(ValueError, match="bool"):
        degrade(HR, MASK.float(), 2, "area")


def test_crop_to_multiple():
    x = torch.zeros(1, 128, 1024)
    assert crop_to_multiple(x, (3, 3)).shape == (1, 126, 1023)
    assert crop_to_multiple(x, (3, 1)).shape == (1, 126, 1024)


@settings(max_examples=30, deadline=None)
@given(
    scale=st.sampled_from([2, 3, 4]),
    blocks=st.tuples(st.integers(1, 4), st.integers(1, 4)),
    fraction=st.sampled_from([0.0, 0.25, 0.5, 1.0]),
    seed=st.integers(0, 2**16),
)
def test_area_matches_a_block_by_block_loop(scale, blocks, fraction, seed):
    gen = torch.Generator().manual_seed(seed)
    hr = torch.rand(blocks[0] * scale, blocks[1] * scale, generator=gen, dtype=torch.float64)
    mask = torch.rand(hr.shape, generator=gen) < 0.6
    lr, lr_mask = degrade(hr, mask, scale, "area", min_valid_fraction=fraction)
    for i in range(blocks[0]):
        for j in range(blocks[1]):
            block = hr[i * scale : (i + 1) * scale, j * scale : (j + 1) * scale]
            valid = mask[i * scale : (i + 1) * scale, j * scale : (j + 1) * scale]
            n = int(valid.sum())
            ok = n > 0 and n >= fraction * scale * scale
            assert bool(lr_mask[i, j]) == ok
            expected = block[valid].mean() if ok else torch.tensor(0.0, dtype=hr.dtype)
            torch.testing.assert_close(lr[i, j], expected)
