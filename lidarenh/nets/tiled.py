"""Apply an image network to full 360-degree lidar images: wrap-around in azimuth, tiling.

A lidar image's first and last columns are neighbours in azimuth, so a network should see them
side by side. :func:`upsample_wrapped` pads each side with ``margin`` columns taken circularly
from the other end and crops the margin away afterwards; the first/last columns then come out
as if the image had no seam. With ``tile_columns`` it does the same for column tiles one at a
time (each with its own circular margin), bounding memory for wide images; as long as
``margin`` covers the network's receptive radius the tiled result equals the untiled one
(crop-centre stitching: no blending and no seams). Rows are never tiled: the top and bottom
beams are true image borders.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

# CARN/CARN-M look 21 LR pixels far (19 3x3 convs before the upsampler, one in it, the exit
# conv at HR); 24 leaves room for the bicubic skip's 2-pixel reach.
DEFAULT_MARGIN = 24


def upsample_wrapped(
    net: Callable[[torch.Tensor], torch.Tensor],
    image: torch.Tensor,
    scale: int | tuple[int, int],
    *,
    tile_columns: int | None = None,
    margin: int = DEFAULT_MARGIN,
) -> torch.Tensor:
    """Run `net` over a full-azimuth image in column tiles with circular context.

    Args:
        net: (B, C, h, w) -> (B, C, h*sy, w*sx).
        image: (B, C, H, W) float tensor; column W-1 is adjacent to column 0.
        scale: the network's upsampling factor s, or (row, column) factors (sy, sx).
        tile_columns: columns per tile (LR pixels); None = the whole width in one piece.
        margin: circular context columns on each side of every tile (LR pixels).

    Returns:
        (B, C, H*sy, W*sx) tensor, same dtype and device as `image`.
    """
    if image.ndim != 4:
        raise ValueError(f"image must be (B, C, H, W), got shape {tuple(image.shape)}")
    if margin < 0 or (tile_columns is not None and tile_columns < 1):
        raise ValueError(f"need margin >= 0 and tile_columns >= 1, got {margin}, {tile_columns}")
    sy, sx = (scale, scale) if isinstance(scale, int) else scale
    b, c, h, w = image.shape
    tile = w if tile_columns is None else min(tile_columns, w)
    out = image.new_empty(b, c, h * sy, w * sx)
    for start in range(0, w, tile):
        stop = min(start + tile, w)
        # column indices modulo W: margins wrap around, even when margin > W
        cols = torch.arange(start - margin, stop + margin, device=image.device) % w
        piece = net(image[..., cols])  # (B, C, sy * H, sx * (stop - start + 2 * margin))
        keep = piece[..., margin * sx : (margin + stop - start) * sx]
        out[..., start * sx : stop * sx] = keep
    return out
