"""Crops wrap around in azimuth: columns modulo W, rows never wrap."""

import numpy as np
import pytest
import torch

from lidarenh.data.crop import crop_wrapped, random_crop_origin
from lidarenh.errors import ConfigError


def test_crop_across_the_seam_is_the_concatenated_ends():
    image = np.arange(4 * 10).reshape(4, 10)
    out = crop_wrapped(image, 1, 8, (2, 5))
    expected = np.concatenate([image[1:3, 8:], image[1:3, :3]], axis=1)
    assert np.array_equal(out, expected)
    assert out[0].tolist() == [18, 19, 10, 11, 12]


def test_crop_inside_is_plain_slice_and_extra_dims_follow():
    image = np.random.default_rng(0).random((6, 12, 3))
    assert np.array_equal(crop_wrapped(image, 2, 3, (3, 4)), image[2:5, 3:7])


def test_rows_do_not_wrap():
    with pytest.raises(ValueError, match="rows"):
        crop_wrapped(np.zeros((4, 10)), 3, 0, (2, 5))


def test_random_origins_cover_every_column_including_the_seam():
    gen = torch.Generator().manual_seed(0)
    origins = [random_crop_origin((8, 16), (4, 8), gen) for _ in range(400)]
    rows = {r for r, _ in origins}
    cols = {c for _, c in origins}
    assert rows == set(range(5))
    assert cols == set(range(16))  # a crop may start at any column, so it may cross the seam


def test_crop_larger_than_image():
    with pytest.raises(ConfigError, match="larger"):
        random_crop_origin((32, 512), (64, 256))
