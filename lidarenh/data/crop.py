"""Crops of 360-degree lidar images that wrap around in azimuth (columns modulo W)."""

from __future__ import annotations

import numpy as np
import torch

from lidarenh.errors import ConfigError


def wrapped_columns(col0: int, width: int, columns: int) -> np.ndarray:
    """(width,) int64 column indices ``col0, col0+1, ...`` modulo `columns`."""
    return (col0 + np.arange(width)) % columns


def crop_wrapped(image: np.ndarray, row0: int, col0: int, size: tuple[int, int]) -> np.ndarray:
    """Crop (H, W, ...) `image` to `size` = (h, w) at (row0, col0); columns wrap past W.

    Rows do not wrap (the top and bottom beams are not neighbours). Returns a copy.
    """
    h, w = size
    rows, columns = image.shape[:2]
    if row0 < 0 or row0 + h > rows:
        raise ValueError(f"rows {row0}..{row0 + h} fall outside an image of {rows} rows")
    return image[row0 : row0 + h].take(wrapped_columns(col0, w, columns), axis=1)


def random_crop_origin(
    shape: tuple[int, int], size: tuple[int, int], generator: torch.Generator | None = None
) -> tuple[int, int]:
    """Uniform (row0, col0) of a `size` crop in an image of `shape`; any column may start it."""
    rows, columns = shape
    h, w = size
    if h > rows or w > columns:
        raise ConfigError(f"crop {h} x {w} is larger than the {rows} x {columns} image")
    row0 = int(torch.randint(0, rows - h + 1, (1,), generator=generator))
    col0 = int(torch.randint(0, columns, (1,), generator=generator))
    return row0, col0
