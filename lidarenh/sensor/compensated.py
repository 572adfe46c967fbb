"""No-returns that a motion compensation moved off the origin, told by a ring field.

A sweep deskewed for the vehicle's motion (nuScenes keeps its sweeps so) moves every point by
the sensor's pose at its firing, the no-returns at (0, 0, 0) too: they land on the sensor's
path during the sweep, a few decimetres from the origin along the motion, one position per
firing, shared by every laser of that firing that saw nothing. On nuScenes they are ~3 % of
the distinct points of a sweep, all in the one direction of the motion, where no image can
give them pixels of their own. A ring field tells them apart: one xyz reported by two lasers
is no measurement (two lasers never see one spot), and a point within `PATH_M` of such a
copy is the path's too (a firing with one laser that saw nothing). Real returns are never
exact copies across rings, so a cloud without such copies loses nothing here.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

PATH_M = 0.01  # metres: a point this near a copy shared by two lasers lies on the path


def moved_no_returns(xyz: np.ndarray, ring: np.ndarray, returns: np.ndarray) -> np.ndarray:
    """(N,) bool, True for the points of `returns` that are moved no-returns (see the module
    docstring): exact copies of one xyz under two rings or more, and the points within
    `PATH_M` of them.

    Args:
        xyz: (N, 3) points, metres; ring: (N,) int ring of each point; returns: (N,) bool,
            the points that are returns otherwise (finite, not at the origin).
    """
    out = np.zeros(len(xyz), bool)
    index = np.flatnonzero(returns)
    if index.size < 2:
        return out
    p = np.asarray(xyz, dtype=np.float32)[index]
    r = np.asarray(ring)[index]
    order = np.lexsort((p[:, 2], p[:, 1], p[:, 0]))
    p, r = p[order], r[order]
    starts = np.flatnonzero(np.r_[True, np.any(p[1:] != p[:-1], axis=1)])
    groups = np.repeat(np.arange(starts.size), np.diff(np.r_[starts, p.shape[0]]))
    shared = (np.minimum.reduceat(r, starts) != np.maximum.reduceat(r, starts))[groups]
    if not shared.any():
        return out
    tree = cKDTree(p[shared].astype(np.float64))
    near = np.isfinite(tree.query(p.astype(np.float64), distance_upper_bound=PATH_M)[0])
    out[index[order[shared | near]]] = True
    return out
