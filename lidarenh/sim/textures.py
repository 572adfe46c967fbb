"""Procedural albedo textures: what a surface reflects at the lidar's 865 nm wavelength.

Every texture is a pure function of the world-space hit point (and the surface normal), so a
surface looks the same from every scan: features the keypoint detector finds are fixed to the
world, as on real walls. Albedo is in [0, 1] for diffuse (Lambertian) surfaces; values above 1
mark retroreflectors (road signs, safety tape): see :mod:`lidarenh.sim.channels`.

Patterns (``Material.pattern``):
    flat     constant albedo (retroreflective plates: albedo > 1).
    noise    base albedo with multi-octave value noise (paint, concrete, linoleum, bark).
    streaks  noise stretched along z (tree bark, wood grain).
    tiles    square tiles of side ``params["tile"]`` with dark grout and per-tile shade.
    road     asphalt with painted lane markings along a weaving centre line, sidewalks, grass.
    facade   building wall with a grid of dark (specular) windows.
    posters  wall with posters, door frames and retroreflective signs in cells along the wall.
    car      car body of one shade with a dark window band.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

_M1 = np.uint32(0x85EBCA6B)
_M2 = np.uint32(0xC2B2AE35)


def hash01(seed: int, *keys: np.ndarray) -> np.ndarray:
    """Deterministic pseudo-random float64 in [0, 1) for integer lattice keys (broadcast)."""
    h = np.uint32((seed * 0x9E3779B1 + 0x7F4A7C15) & 0xFFFFFFFF)
    for k in keys:
        h = h ^ np.asarray(k, dtype=np.int64).astype(np.uint32)
        h = h * _M1
        h = h ^ (h >> np.uint32(15))
        h = h * _M2
        h = h ^ (h >> np.uint32(13))
    return np.asarray(h, dtype=np.float64) * (1.0 / 4294967296.0)


_TABLE_BITS = 16
_P1, _P2, _P3 = 73856093, 19349663, 83492791  # large odd multipliers spread the lattice


_P4 = 2654435761


@lru_cache(maxsize=1)
def _lattice() -> np.ndarray:
    """(2**16,) float32 random lattice values shared by all seeds (fixed; fits in L2 cache)."""
    return np.random.default_rng(0x5EED).random(1 << _TABLE_BITS).astype(np.float32)


def value_noise(points: np.ndarray, scale: float | np.ndarray, seed: int) -> np.ndarray:
    """Smooth 3-D value noise in [0, 1] with features of about `scale` metres.

    Lattice values come from a seeded table indexed by a linear hash of the cell (one
    multiply-add per corner instead of a full integer mix: the texture budget of a scan).

    Args:
        points: (N, 3) float64 world coordinates, metres.
        scale: feature size, a scalar or one per point (N,).
    """
    s = np.asarray(scale, dtype=np.float64)
    q = points.T / s if s.ndim else points.T * (1.0 / float(s))  # (3, N): contiguous rows
    i = np.floor(q)
    f = (q - i).astype(np.float32)  # weights in float32: half the memory traffic
    u = f * f * (np.float32(3.0) - np.float32(2.0) * f)  # smoothstep: smooth across cells
    v = np.float32(1.0) - u
    i = i.astype(np.int64)
    base = i[0] * _P1 + i[1] * _P2 + i[2] * _P3 + seed * _P4
    table, mask = _lattice(), (1 << _TABLE_BITS) - 1
    out = np.zeros(points.shape[0], dtype=np.float32)
    for dx in (0, 1):
        wx = u[0] if dx else v[0]
        for dy in (0, 1):
            wxy = wx * (u[1] if dy else v[1])
            for dz in (0, 1):
                w = wxy * (u[2] if dz else v[2])
                out += w * table[(base + (dx * _P1 + dy * _P2 + dz * _P3)) & mask]
    return out.astype(np.float64)


def fbm(points: np.ndarray, scale: float, seed: int, octaves: int = 2) -> np.ndarray:
    """Fractal sum of `octaves` value-noise layers, each half the size; in [0, 1]."""
    total, weight, norm = np.zeros(len(points)), 1.0, 0.0
    for k in range(octaves):
        total += weight * value_noise(points, scale / 2**k, seed + 101 * k)
        norm += weight
        weight *= 0.5
    return total / norm


@dataclass
class Material:
    """A surface's albedo pattern.

    Attributes:
        pattern: one of the patterns in the module docstring.
        albedo: mean diffuse albedo in [0, 1].
        contrast: relative amplitude of the noise (0 = flat colour).
        scale: feature size of the noise, metres.
        seed: texture seed (different surfaces, different noise).
        params: pattern-specific values (tile size, road centre line, window grid, ...).
    """

    pattern: str = "noise"
    albedo: float = 0.5
    contrast: float = 0.3
    scale: float = 0.5
    seed: int = 0
    params: dict = field(default_factory=dict)

    def shade(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """(N,) albedo at world hit points (N, 3) with unit normals (N, 3)."""
        if len(points) == 0:
            return np.zeros(0)
        return _PATTERNS[self.pattern](self, points, normals)


def _noisy(m: Material, points: np.ndarray, albedo: np.ndarray | float = None) -> np.ndarray:
    base = m.albedo if albedo is None else albedo
    n = fbm(points, m.scale, m.seed)
    return np.clip(base * (1.0 + 2.0 * m.contrast * (n - 0.5)), 0.0, 1.0)


def _noise(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    return _noisy(m, points)


def _flat(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    return np.full(len(points), m.albedo)


def _streaks(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    stretched = points * np.array([1.0, 1.0, 0.15])
    return _noisy(m, stretched)


def _tiles(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    tile = m.params.get("tile", 0.6)
    grout = m.params.get("grout", 0.012)
    ix, iy = np.floor(points[:, 0] / tile), np.floor(points[:, 1] / tile)
    fx, fy = points[:, 0] - ix * tile, points[:, 1] - iy * tile
    shade = m.albedo * (1.0 + m.contrast * (hash01(m.seed, ix, iy) - 0.5))
    out = _noisy(m, points, shade)
    line = (np.minimum(fx, tile - fx) < grout) | (np.minimum(fy, tile - fy) < grout)
    return np.where(line, m.albedo * 0.35, out)


def _where(mask: np.ndarray, fn, points: np.ndarray, normals: np.ndarray, out: np.ndarray) -> None:
    """out[mask] = fn(points[mask], normals[mask]): costly textures only where they show."""
    if mask.any():
        out[mask] = fn(points[mask], normals[mask])


def _road(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Asphalt lanes, dashed centre line, solid edges, sidewalk tiles and grass beyond."""
    p = m.params
    x, y = points[:, 0], points[:, 1]
    yc = p["y0"] + p["amplitude"] * np.sin(2.0 * np.pi * (x - p["x0"]) / p["wavelength"])
    d = y - yc
    ad = np.abs(d)
    lanes = ad < p["half_width"] + p["parking"]
    side = ~lanes & (ad < p["sidewalk"])
    out = np.empty(len(points))
    _where(lanes, lambda q, n: _noisy(m, q, 0.09), points, normals, out)
    tiles = Material("tiles", 0.3, 0.25, 0.3, m.seed + 7, {"tile": 0.4})
    _where(side, lambda q, n: _tiles(tiles, q, n), points, normals, out)
    grass = Material("noise", 0.35, 0.5, 0.7, m.seed + 9)
    _where(~lanes & ~side, lambda q, n: _noisy(grass, q), points, normals, out)
    dashed = (ad < 0.07) & (np.mod(x, 9.0) < 3.0)
    edge = np.abs(ad - p["half_width"] + 0.25) < 0.08
    out[dashed | edge] = 0.75
    return out


def _facade(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Wall with a window grid; glass is very dark at 865 nm (and specular: no return)."""
    p = m.params
    s = np.where(np.abs(normals[:, 1]) > np.abs(normals[:, 0]), points[:, 0], points[:, 1])
    z = points[:, 2]
    cw, ch = p.get("cell_w", 3.0), p.get("cell_h", 3.2)
    fs, fz = np.mod(s, cw), np.mod(z - 0.9, ch)
    window = (fs > 0.8) & (fs < cw - 0.8) & (fz > 0.0) & (fz < 1.7) & (z > 2.5)
    out = np.full(len(points), 0.015)
    _where(~window, lambda q, n: _noisy(m, q), points, normals, out)
    return out


def _posters(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Posters, door frames and signs in cells of ``params["spacing"]`` m along each wall.

    The wall coordinate is x on walls facing +-y and y on walls facing +-x, so a corridor's
    walls are textured along its axis while their geometry stays flat.
    """
    p = m.params
    spacing, floor_z = p.get("spacing", 2.5), p.get("floor_z", 0.0)
    along_x = np.abs(normals[:, 1]) > np.abs(normals[:, 0])
    s = np.where(along_x, points[:, 0], points[:, 1])
    face = along_x * 2 + ((normals[:, 0] + normals[:, 1]) > 0)
    z = points[:, 2] - floor_z
    cell = np.floor(s / spacing)
    u = s - cell * spacing
    r = [hash01(m.seed, cell, face, k) for k in range(5)]
    kind = r[0]
    poster_cut, door_cut, sign_cut = p.get("mix", (0.45, 0.65, 0.8))
    # posters: a white border around a binary (high-contrast) pattern unique to the cell
    w, h, o = 0.6 + 0.6 * r[1], 0.7 + 0.5 * r[2], 0.1 + 0.5 * r[3] * (spacing - 1.4)
    poster = (kind < poster_cut) & (u > o) & (u < o + w) & (z > 1.0) & (z < 1.0 + h)
    border = np.minimum.reduce([u - o, o + w - u, z - 1.0, 1.0 + h - z]) < 0.04
    # doors: dark frame, wood panel
    o_d = 0.1 + r[3] * (spacing - 1.2)
    door = (kind >= poster_cut) & (kind < door_cut) & (u > o_d) & (u < o_d + 1.0) & (z < 2.15)
    frame = door & (np.minimum.reduce([u - o_d, o_d + 1.0 - u, 2.15 - z]) < 0.08)
    # signs: retroreflective plates (albedo > 1) with dark lettering
    o_s = 0.2 + r[2] * (spacing - 0.8)
    sign = (kind >= door_cut) & (kind < sign_cut) & (u > o_s) & (u < o_s + 0.6)
    sign &= (z > 1.9) & (z < 2.25)
    letters = np.sin(2 * np.pi * (u - o_s) / (0.06 + 0.05 * r[1])) > 0.6

    out = np.empty(len(points))
    _where(~(poster | door | sign), lambda q, n: _noisy(m, q), points, normals, out)
    art = poster & ~border
    if art.any():
        local = np.column_stack([u[art], z[art], cell[art]])
        freq = 0.08 + 0.12 * r[4][art]
        out[art] = np.where(value_noise(local, freq, m.seed + 3) > 0.5, 0.85, 0.12)
    out[poster & border] = 0.9
    wood = Material("noise", 0.32, 0.4, 0.25, m.seed + 5)
    panel = door & ~frame
    _where(panel, lambda q, n: _noisy(wood, q * [1.0, 1.0, 0.2]), points, normals, out)
    out[frame] = 0.05
    out[sign] = np.where(letters[sign], 0.1, 1.8)
    return out


def _car(m: Material, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    z = points[:, 2] - m.params.get("ground_z", 0.0)
    glass = (z > 1.0) & (z < 1.4) & (np.abs(normals[:, 2]) < 0.5)
    out = np.full(len(points), 0.02)
    _where(~glass, lambda q, n: _noisy(m, q), points, normals, out)
    return out


_PATTERNS = {
    "flat": _flat,
    "noise": _noise,
    "streaks": _streaks,
    "tiles": _tiles,
    "road": _road,
    "facade": _facade,
    "posters": _posters,
    "car": _car,
}
