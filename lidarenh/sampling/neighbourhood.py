"""The prior work's sampling (Zhang et al. 2023): k x k pixel neighbourhoods around keypoints.

The paper names each setting ``sig_rng`` (its Table "error" caption: "sig and rng represent the
size of neighboring point areas for the signal and range images"), so ``4_7`` takes 4 x 4
pixels around every signal keypoint and 7 x 7 around every range keypoint. The sizes are data
(``PriorWork``), so the other reading is one YAML line away.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.errors import ConfigError


@dataclass(frozen=True)
class PriorWork:
    """One prior-work baseline: `sig` x `sig` pixels around signal keypoints, `rng` x `rng`
    around range keypoints."""

    name: str
    sig: int
    rng: int

    def __post_init__(self) -> None:
        if self.sig < 1 or self.rng < 1:
            raise ConfigError(f"prior work {self.name!r}: neighbourhood sizes must be >= 1")

    @classmethod
    def parse(cls, name: str) -> PriorWork:
        """``"4_7"`` -> PriorWork("4_7", sig=4, rng=7)."""
        try:
            sig, rng = (int(v) for v in name.split("_"))
        except ValueError:
            raise ConfigError(f"prior work {name!r}: expected 'sig_rng' sizes like 4_7") from None
        return cls(name, sig, rng)


PAPER_PRIOR_WORK = ("4_7", "5_5", "7_5")


def neighbourhood_pixels(rows: np.ndarray, cols: np.ndarray, size: int, shape: tuple[int, int]):
    """All pixels of the size x size windows around (rows, cols); columns wrap, rows clip.

    Even sizes extend one pixel further up/left (offsets -size//2 .. size - size//2 - 1).

    Returns:
        rows, cols int64 arrays of length N * size**2 (duplicates left in).
    """
    h, w = shape
    off = np.arange(size) - size // 2
    dr, dc = np.meshgrid(off, off, indexing="ij")
    r = np.clip(rows[:, None] + dr.reshape(1, -1), 0, h - 1).reshape(-1)
    c = ((cols[:, None] + dc.reshape(1, -1)) % w).reshape(-1)
    return r.astype(np.int64), c.astype(np.int64)
