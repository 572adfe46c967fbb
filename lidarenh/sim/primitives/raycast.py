"""Vectorised ray casting of a whole lidar scan against a list of primitives.

A scan is an (H, W) grid of rays. Testing every ray against every primitive would cost
H*W*len(primitives); instead each bounded primitive is tested only against the rows and
columns whose beams can reach its bounding sphere (a view cone computed from the mid-scan pose,
widened by how far the sensor moves and turns during the sweep). Unbounded primitives (ground,
rooms) are tested against every ray.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class ScanView:
    """Where the sensor looks during one sweep, for culling.

    Attributes:
        origin: (3,) mid-scan sensor position, world metres.
        rotation: (3, 3) mid-scan world <- sensor rotation.
        column_azimuth: (W,) azimuth of each destaggered column in the sensor frame, radians.
        row_altitude: (H,) elevation of each row in the sensor frame, radians.
        margin_m: how far any column's origin is from `origin` (sensor travel in the sweep).
        margin_rad: angular slack: rotation during the sweep, tilt, column spacing.
        max_range: primitives entirely beyond this distance are skipped, metres.
    """

    origin: np.ndarray
    rotation: np.ndarray
    column_azimuth: np.ndarray
    row_altitude: np.ndarray
    margin_m: float
    margin_rad: float
    max_range: float

    def window(self, center: np.ndarray, radius: float) -> tuple[slice, object] | None:
        """Rows (a slice) and columns (slice or index array) that may see the sphere.

        Returns None when the sphere is out of range.
        """
        p = self.rotation.T @ (center - self.origin)
        dist = float(np.linalg.norm(p))
        rad = radius + self.margin_m + 0.05  # 5 cm: the beam-origin circle of the sensor
        if dist - rad > self.max_range:
            return None
        if dist <= rad * 1.05:
            return slice(None), slice(None)
        alpha = np.arcsin(rad / dist) + self.margin_rad
        elev = np.arcsin(p[2] / dist)
        rows = np.nonzero(np.abs(self.row_altitude - elev) <= alpha)[0]
        if len(rows) == 0:
            return None
        row_slice = slice(int(rows.min()), int(rows.max()) + 1)
        if abs(elev) + alpha >= np.pi / 2 - 1e-3:
            return row_slice, slice(None)
        half = np.arcsin(min(1.0, np.sin(alpha) / np.cos(abs(elev) + alpha)))
        az = np.arctan2(p[1], p[0])
        diff = np.angle(np.exp(1j * (self.column_azimuth - az)))
        cols = np.nonzero(np.abs(diff) <= half)[0]
        if len(cols) == 0:
            return None
        if len(cols) == len(self.column_azimuth):
            return row_slice, slice(None)
        return row_slice, cols


@dataclass
class Hits:
    """Nearest hit of every ray.

    Attributes:
        distance: (H, W) float64 metres from ray origin, inf where nothing was hit (sky).
        primitive: (H, W) int32 index of the primitive hit, -1 for none.
        normal: (H, W, 3) float64 unit normal facing the ray, 0 where nothing was hit.
        albedo: (H, W) float64 surface albedo (>1 = retroreflector), 0 where nothing was hit.
        point: (H, W, 3) float64 world hit point (origin where nothing was hit).
    """

    distance: np.ndarray
    primitive: np.ndarray
    normal: np.ndarray
    albedo: np.ndarray
    point: np.ndarray


def cast_rays(
    primitives: list, origins: np.ndarray, directions: np.ndarray, view: ScanView
) -> Hits:
    """Nearest hits of (H, W) rays.

    Args:
        primitives: objects with intersect/normals/bounds/shade (see primitives.shapes).
        origins: (H, W, 3) float64 world ray origins, metres.
        directions: (H, W, 3) float64 unit world directions.
        view: culling information for this sweep.
    """
    h, w, _ = origins.shape
    best = np.full(h * w, np.inf)
    which = np.full(h * w, -1, dtype=np.int32)
    flat_o, flat_d = origins.reshape(-1, 3), directions.reshape(-1, 3)
    pixel = np.arange(h * w).reshape(h, w)
    for k, prim in enumerate(primitives):
        b = prim.bounds()
        win = (slice(None), slice(None)) if b is None else view.window(b[0], b[1])
        if win is None:
            continue
        if win == (slice(None), slice(None)):
            t = prim.intersect(flat_o, flat_d)
            closer = np.nonzero(t < best)[0]
        else:
            idx = pixel[win].ravel()  # the window's pixels, flat
            t = prim.intersect(flat_o[idx], flat_d[idx])
            sel = np.nonzero(t < best[idx])[0]
            closer, t = idx[sel], t[sel]
            if len(closer):
                best[closer] = t
                which[closer] = k
            continue
        best[closer] = t[closer]
        which[closer] = k
    best, which = best.reshape(h, w), which.reshape(h, w)
    return _shade(primitives, origins, directions, best, which)


def _shade(primitives, origins, directions, best, which) -> Hits:
    """Normals and albedo of the winning primitive of every pixel, one primitive at a time."""
    h, w = best.shape
    flat = which.ravel()
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat + 1, minlength=len(primitives) + 1)
    normal = np.zeros((h * w, 3))
    albedo = np.zeros(h * w)
    o, d = origins.reshape(-1, 3), directions.reshape(-1, 3)
    t = np.where(np.isfinite(best), best, 0.0).ravel()
    point = o + t[:, None] * d
    start = counts[0]  # pixels with no hit come first (index -1)
    for k, prim in enumerate(primitives):
        n_k = counts[k + 1]
        if n_k == 0:
            continue
        idx = order[start : start + n_k]
        start += n_k
        p = point[idx]
        n = np.asarray(prim.normals(p), dtype=np.float64)
        facing = np.einsum("ij,ij->i", n, d[idx])
        n = np.where((facing > 0)[:, None], -n, n)  # normals face the ray
        normal[idx] = n
        albedo[idx] = prim.shade(p, n)
    return Hits(
        distance=best,
        primitive=which,
        normal=normal.reshape(h, w, 3),
        albedo=albedo.reshape(h, w),
        point=point.reshape(h, w, 3),
    )
