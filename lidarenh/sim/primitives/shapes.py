"""Analytic scene primitives: ray intersection, surface normal, bounding sphere, albedo.

Every primitive answers for N rays at once:

* ``intersect(o, d) -> t``: (N,) distance along the unit direction d from origin o to the first
  hit in front of the origin, ``inf`` where the ray misses;
* ``normals(p)``: (N, 3) unit outward normals at hit points p (the caster flips them to face
  the ray);
* ``bounds()``: (centre (3,), radius) of a bounding sphere for view culling, or None for
  surfaces that fill the view (ground, rooms);
* ``shade(p, n)``: (N,) albedo from its :class:`~lidarenh.sim.textures.Material`.

All coordinates are world metres, z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lidarenh.sim.textures import Material, value_noise

EPS = 1e-6


def _safe_inverse(d: np.ndarray) -> np.ndarray:
    """1/d with exact zeros nudged, so slab tests never divide by zero."""
    return 1.0 / np.where(np.abs(d) < 1e-12, 1e-12, d)


@dataclass
class Plane:
    """Infinite plane ``n . x = offset`` (ground of flat scenes)."""

    normal: tuple[float, float, float]
    offset: float
    material: Material = field(default_factory=Material)

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        n = np.asarray(self.normal)
        denom = d @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (self.offset - o @ n) / denom
        return np.where(t > EPS, t, np.inf)

    def normals(self, p: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.normal, dtype=np.float64), p.shape)

    def bounds(self) -> None:
        return None

    def shade(self, p: np.ndarray, n: np.ndarray) -> np.ndarray:
        return self.material.shade(p, n)


@dataclass
class Box:
    """Solid box of half sizes `half` (m) about `center`, rotated by `yaw` (rad) about z."""

    center: tuple[float, float, float]
    half: tuple[float, float, float]
    yaw: float = 0.0
    material: Material = field(default_factory=Material)

    def _local(self, v: np.ndarray, point: bool) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        q = v - np.asarray(self.center) if point else v
        return np.column_stack([c * q[:, 0] + s * q[:, 1], -s * q[:, 0] + c * q[:, 1], q[:, 2]])

    def _slabs(self, o: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo, ld = self._local(o, True), self._local(d, False)
        inv = _safe_inverse(ld)
        h = np.asarray(self.half)
        t1, t2 = (-h - lo) * inv, (h - lo) * inv
        return np.minimum(t1, t2).max(axis=1), np.maximum(t1, t2).min(axis=1)

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        t_in, t_out = self._slabs(o, d)
        return np.where((t_out >= t_in) & (t_in > EPS), t_in, np.inf)

    def normals(self, p: np.ndarray) -> np.ndarray:
        q = self._local(p, True) / np.asarray(self.half)
        axis = np.argmax(np.abs(q), axis=1)
        n_local = np.zeros_like(q)
        n_local[np.arange(len(q)), axis] = np.sign(q[np.arange(len(q)), axis])
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.column_stack(
            [
                c * n_local[:, 0] - s * n_local[:, 1],
                s * n_local[:, 0] + c * n_local[:, 1],
                n_local[:, 2],
            ]
        )

    def bounds(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, dtype=np.float64), float(np.linalg.norm(self.half))

    def shade(self, p: np.ndarray, n: np.ndarray) -> np.ndarray:
        return self.material.shade(p, n)


@dataclass
class Room(Box):
    """The inside of a box (floor, walls, ceiling): rays from inside hit its far side.

    ``floor``, ``walls`` and ``ceiling`` materials are picked by the normal of the hit face.
    """

    floor: Material = field(default_factory=Material)
    walls: Material = field(default_factory=Material)
    ceiling: Material = field(default_factory=Material)

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        t_in, t_out = self._slabs(o, d)
        return np.where((t_out >= t_in) & (t_out > EPS), t_out, np.inf)

    def bounds(self) -> None:
        return None

    def shade(self, p: np.ndarray, n: np.ndarray) -> np.ndarray:
        out = self.walls.shade(p, n)
        for mat, pick in ((self.floor, n[:, 2] > 0.5), (self.ceiling, n[:, 2] < -0.5)):
            if pick.any():
                out[pick] = mat.shade(p[pick], n[pick])
        return out


@dataclass
class Cylinder:
    """Vertical cylinder (pole, trunk, pillar) of `radius` about (x, y) from z0 to z1; no caps."""

    x: float
    y: float
    radius: float
    z0: float
    z1: float
    material: Material = field(default_factory=Material)

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        ox, oy = o[:, 0] - self.x, o[:, 1] - self.y
        a = d[:, 0] ** 2 + d[:, 1] ** 2
        b = ox * d[:, 0] + oy * d[:, 1]
        c = ox**2 + oy**2 - self.radius**2
        disc = b * b - a * c
        with np.errstate(invalid="ignore", divide="ignore"):
            t = (-b - np.sqrt(disc)) / a
        z = o[:, 2] + t * d[:, 2]
        ok = (disc > 0) & (t > EPS) & (z >= self.z0) & (z <= self.z1)
        return np.where(ok, t, np.inf)

    def normals(self, p: np.ndarray) -> np.ndarray:
        n = np.column_stack([p[:, 0] - self.x, p[:, 1] - self.y, np.zeros(len(p))])
        return n / self.radius

    def bounds(self) -> tuple[np.ndarray, float]:
        half_h = 0.5 * (self.z1 - self.z0)
        c = np.array([self.x, self.y, 0.5 * (self.z0 + self.z1)])
        return c, float(np.hypot(self.radius, half_h))

    def shade(self, p: np.ndarray, n: np.ndarray) -> np.ndarray:
        return self.material.shade(p, n)


@dataclass
class Ellipsoid:
    """Axis-aligned ellipsoid (tree canopy, bush); `porosity` in [0, 1) punches world-fixed
    holes (gaps between leaves) through which rays pass to what lies behind."""

    center: tuple[float, float, float]
    radii: tuple[float, float, float]
    porosity: float = 0.0
    material: Material = field(default_factory=Material)

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        r = np.asarray(self.radii)
        lo, ld = (o - np.asarray(self.center)) / r, d / r
        a = np.einsum("ij,ij->i", ld, ld)
        b = np.einsum("ij,ij->i", lo, ld)
        c = np.einsum("ij,ij->i", lo, lo) - 1.0
        disc = b * b - a * c
        with np.errstate(invalid="ignore"):
            t = (-b - np.sqrt(disc)) / a
        ok = (disc > 0) & (t > EPS)
        if self.porosity > 0 and ok.any():
            idx = np.nonzero(ok)[0]
            hit = o[idx] + t[idx, None] * d[idx]
            ok[idx] = value_noise(hit, 0.25, self.material.seed + 17) > self.porosity
        return np.where(ok, t, np.inf)

    def normals(self, p: np.ndarray) -> np.ndarray:
        r = np.asarray(self.radii)
        n = (p - np.asarray(self.center)) / r**2
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def bounds(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, dtype=np.float64), float(max(self.radii))

    def shade(self, p: np.ndarray, n: np.ndarray) -> np.ndarray:
        return self.material.shade(p, n)


@dataclass
class HeightField:
    """Uneven ground ``z = base + sum_k amp_k sin(kx_k x + ky_k y + phase_k)``.

    Intersection: start on the mean plane and take Newton steps on
    ``f(t) = o_z + t d_z - h(o + t d)``; rays that do not converge (grazing the crest of a hill)
    are misses, as grazing returns are lost by the sensor anyway. Only downward rays are
    tested, so hills higher than the sensor are not seen (the terrain here stays low).
    """

    base: float
    amp: np.ndarray
    kx: np.ndarray
    ky: np.ndarray
    phase: np.ndarray
    material: Material = field(default_factory=Material)
    iterations: int = 6

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        arg = np.multiply.outer(x, self.kx) + np.multiply.outer(y, self.ky) + self.phase
        return self.base + np.sin(arg) @ self.amp

    def _gradient(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        arg = np.multiply.outer(x, self.kx) + np.multiply.outer(y, self.ky) + self.phase
        c = np.cos(arg) * self.amp
        return c @ self.kx, c @ self.ky

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        t_out = np.full(len(o), np.inf)
        down = np.nonzero(d[:, 2] < -1e-3)[0]
        if len(down) == 0:
            return t_out
        od, dd = o[down], d[down]
        t = (self.base - od[:, 2]) / dd[:, 2]
        active = np.arange(len(down))  # rays still moving: converged ones drop out
        for _ in range(self.iterations):
            oa, da, ta = od[active], dd[active], t[active]
            x, y = oa[:, 0] + ta * da[:, 0], oa[:, 1] + ta * da[:, 1]
            arg = np.multiply.outer(x, self.kx) + np.multiply.outer(y, self.ky) + self.phase
            f = oa[:, 2] + ta * da[:, 2] - self.base - np.sin(arg) @ self.amp
            c = np.cos(arg) * self.amp
            fp = da[:, 2] - (c @ self.kx) * da[:, 0] - (c @ self.ky) * da[:, 1]
            t[active] = ta - f / np.where(np.abs(fp) < 1e-6, -1e-6, fp)
            active = active[np.abs(f) > 1e-6]
            if len(active) == 0:
                break
        x, y = od[:, 0] + t * dd[:, 0], od[:, 1] + t * dd[:, 1]
        f = od[:, 2] + t * dd[:, 2] - self.height(x, y)
        ok = (np.abs(f) < 0.005) & (t > EPS)
        t_out[down[ok]] = t[ok]
        return t_out

    def normals(self, p: np.ndarray) -> np.ndarray:
        gx, gy = self._gradient(p[:, 0], p[:, 1])
        n = np.column_stack([-gx, -gy, np.ones(len(p))])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def bounds(self) -> None:
        return None

    def shade(self, p: np.ndarray, n: np.ndarray) -> np.ndarray:
        return self.material.shade(p, n)
