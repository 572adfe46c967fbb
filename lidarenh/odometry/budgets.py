"""Equal-budget baselines: voxel, uniform-random and farthest-point subsamples of a raw cloud.

A keypoint sampler keeps a few hundred points of a scan; comparing it with KISS-ICP on every
point, or on a voxel grid that keeps four times as many, says little about the sampler. These
subsamplers keep exactly ``k`` points of the same scan, chosen without looking at images:

- ``voxel``: one point per voxel (the first in input order, as KISS-ICP keeps), on the finest
  grid of a geometric ladder of voxel sizes (ratio :data:`VOXEL_RATIO`) that holds at most k
  voxels, topped up to k with the next finer grid's points, drawn at random;
- ``random``: k points drawn uniformly without replacement;
- ``fps``: farthest-point sampling (each next point the one farthest from those chosen),
  started at the scan's first point: the spatially most even subset.

All three are deterministic: the random draws are seeded by (seed, frame index). The points
offered are the scan's returns inside KISS-ICP's range window (the ones it would register).
"""

from __future__ import annotations

import numba
import numpy as np

from lidarenh.errors import ConfigError

SAMPLERS = ("voxel", "random", "fps")
VOXEL_RATIO = 1.15
VOXEL_RANGE_M = (0.01, 100.0)


@numba.njit(cache=True)
def _fps_order(xyz: np.ndarray, k: int) -> np.ndarray:  # pragma: no cover - compiled
    n = xyz.shape[0]
    order = np.empty(k, np.int64)
    best = np.full(n, np.inf)
    current = 0
    for j in range(k):
        order[j] = current
        cx, cy, cz = xyz[current, 0], xyz[current, 1], xyz[current, 2]
        far, far_d = 0, -1.0
        for i in range(n):
            dx, dy, dz = xyz[i, 0] - cx, xyz[i, 1] - cy, xyz[i, 2] - cz
            d = dx * dx + dy * dy + dz * dz
            if d < best[i]:
                best[i] = d
            if best[i] > far_d:
                far_d = best[i]
                far = i
        current = far
    return order


def _voxel_keys(xyz: np.ndarray, size: float) -> np.ndarray:
    """One int64 key per point for the voxel it falls in (21 bits per axis)."""
    cells = np.floor(xyz / size).astype(np.int64) + (1 << 20)
    return (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]


class BudgetSampler:
    """Subsamples of one scan's points `xyz` (N, 3) metres at any budget, for frame `frame`.

    Work shared between budgets is done once per scan and cached: the farthest-point order
    (its first k points are the k-point FPS sample), the random permutation and each voxel
    grid's first points.
    """

    def __init__(self, xyz: np.ndarray, frame: int, seed: int = 0):
        self.xyz = np.ascontiguousarray(xyz, dtype=np.float64).reshape(-1, 3)
        self.rng = np.random.default_rng([seed, frame])
        self._perm: np.ndarray | None = None
        self._fps = np.zeros(0, np.int64)
        self._grids: dict[int, np.ndarray] = {}
        lo, hi = VOXEL_RANGE_M
        self._sizes = hi / VOXEL_RATIO ** np.arange(int(np.log(hi / lo) / np.log(VOXEL_RATIO)))

    def __len__(self) -> int:
        return len(self.xyz)

    def sample(self, kind: str, k: int) -> np.ndarray:
        """Sorted indices (k,) of a k-point subsample of `kind` (all points when k >= N)."""
        k = int(min(max(k, 0), len(self.xyz)))
        if k == len(self.xyz):
            return np.arange(k)
        if kind == "random":
            if self._perm is None:
                self._perm = self.rng.permutation(len(self.xyz))
            return np.sort(self._perm[:k])
        if kind == "fps":
            if len(self._fps) < k:
                self._fps = _fps_order(self.xyz, k)
            return np.sort(self._fps[:k])
        if kind == "voxel":
            return self._voxel(k)
        raise ConfigError(f"equal-budget sampler: expected one of {SAMPLERS}, found {kind!r}")

    def _grid(self, level: int) -> np.ndarray:
        """Sorted indices of the first point in each voxel of ladder step `level`."""
        if level not in self._grids:
            size = self._sizes[min(level, len(self._sizes) - 1)]
            _, first = np.unique(_voxel_keys(self.xyz, size), return_index=True)
            self._grids[level] = np.sort(first)
        return self._grids[level]

    def _voxel(self, k: int) -> np.ndarray:
        """The finest ladder grid with <= k voxels, topped up from the next finer one."""
        lo, hi = 0, len(self._sizes) - 1  # level 0 = coarsest (fewest voxels)
        if len(self._grid(hi)) <= k:
            coarse, fine = self._grid(hi), np.arange(len(self.xyz))
        elif len(self._grid(lo)) > k:
            coarse, fine = np.zeros(0, np.int64), self._grid(lo)
        else:
            while hi - lo > 1:  # invariant: grid(lo) <= k < grid(hi)
                mid = (lo + hi) // 2
                lo, hi = (mid, hi) if len(self._grid(mid)) <= k else (lo, mid)
            coarse, fine = self._grid(lo), self._grid(hi)
        extra = np.setdiff1d(fine, coarse, assume_unique=True)
        pick = self.rng.choice(len(extra), size=k - len(coarse), replace=False)
        return np.sort(np.concatenate([coarse, extra[pick]]))


def parse_budget(entry, raw_points: int) -> int:
    """Points per frame of a sweep entry: an int (points) or a string ``"1.5%"`` (of raw)."""
    if isinstance(entry, str) and entry.strip().endswith("%"):
        try:
            share = float(entry.strip()[:-1])
        except ValueError:
            share = -1.0
        if not 0.0 < share <= 100.0:
            raise ConfigError(f"budgets: expected a percent in (0, 100], found {entry!r}")
        return max(1, int(round(raw_points * share / 100.0)))
    if isinstance(entry, bool) or not isinstance(entry, (int, float)) or entry < 1:
        raise ConfigError(f"budgets: expected points per frame >= 1 or a percent, found {entry!r}")
    return int(entry)


def budget_label(entry) -> str:
    """The results' ``budget`` cell of a sweep entry: ``500`` or ``1.5%``."""
    return entry.strip() if isinstance(entry, str) else f"{int(entry)}"
