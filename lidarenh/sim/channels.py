"""The sensor's physics: from ray hits to the four Ouster channels.

Model (one 865 nm laser pulse per pixel, a photon-counting receiver):

* **Signal** (photons of the returned pulse): ``S = K * a * cos(i) / R^2`` for a diffuse
  surface of albedo ``a`` hit at incidence angle ``i`` and range ``R`` (inverse-square law,
  Lambert's cosine law), ``K = SIGNAL_GAIN``. With a near field ``r0`` (off by default) the
  signal stops growing closer than ``r0``: ``R^2`` becomes ``max(R, r0)^2``, the receiver
  seeing only part of a near spot. On the real OS0 recordings here signal x max(R, 5 m)^2
  follows the calibrated reflectivity better than signal x R^2
  (``eval/studies/colour_range_rule.py``).
  Retroreflectors (albedo > 1) send light back towards the source almost independently of the
  incidence: ``S = K * g * cos(i)^0.2 / R^2`` with a gain ``g = 1 + 20 (a - 1)``. The
  measured signal is Poisson (shot noise) around S.
* **Detection**: a return is reported with probability ``sigmoid((S - S_MIN) / S_SOFT)``, never
  beyond the model's rated range (OS0 50 m, OS1 120 m, OS2 240 m), never on the sky, on very
  dark or specular surfaces (albedo < 0.03: window glass, black rubber) or at grazing
  incidence (cos i < 0.06). No return = range 0, signal 0, reflectivity 0.
* **Range**: true distance plus Gaussian noise of standard deviation
  ``RANGE_NOISE_M + RANGE_NOISE_PER_M * R + RANGE_NOISE_SNR / sqrt(S)`` (cm level, growing with
  range and with weak returns), reported in millimetres as the sensor does.
* **Reflectivity**: the sensor's range-calibrated reflectivity, ``100 a`` for diffuse targets
  with the residual incidence dependence ``sqrt(cos i)`` and the signal's relative noise;
  retroreflectors map into 101-255. Integer, 0-255.
* **Near-IR** (ambient light in the 865 nm band, measured at every pixel, return or not):
  outdoors, the sun (Lambertian) on surfaces that see it, nothing of it on surfaces in the
  shade of another object (:func:`sun_shadow`: a ray from the hit point towards the sun),
  plus a diffuse sky term on every surface, and a sky radiance falling with elevation where
  the beam sees sky; indoors, dim lamps
  (inverse-square, cosine). Poisson photon noise plus Gaussian read noise. Integer counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.sim.primitives.raycast import cast_rays

SIGNAL_GAIN = 30000.0  # photons from albedo 1 at 1 m, normal incidence
S_MIN, S_SOFT = 3.0, 0.6  # detection threshold and softness, photons
MIN_ALBEDO, MIN_COS = 0.03, 0.06
RANGE_NOISE_M, RANGE_NOISE_PER_M, RANGE_NOISE_SNR = 0.005, 0.0004, 0.02
READ_NOISE = 3.0  # near-IR read noise, counts
MAX_RANGE_M = {"OS-0": 50.0, "OS-1": 120.0, "OS-2": 240.0}
SHADOW_BIAS_M = 0.02  # shadow rays start this far off the surface, so it does not shade itself


def max_range_for(model: str) -> float:
    """Rated range of an Ouster product line (``"OS-0-128"`` -> 50 m); 100 m if unknown."""
    return MAX_RANGE_M.get(model[:4].upper(), 100.0)


@dataclass
class Lighting:
    """Ambient light at 865 nm.

    Attributes:
        outdoor: True for sun and sky, False for lamps.
        sun_direction: (3,) unit vector towards the sun (outdoor).
        sun: near-IR counts from albedo 1 facing the sun.
        sky: diffuse sky counts on an upward surface of albedo 1; the sky itself is brighter.
        lamps: (K, 3) lamp positions, world metres (indoor).
        lamp_power: counts from albedo 1 at 1 m facing a lamp.
        dark: dark-current offset, counts.
    """

    outdoor: bool
    sun_direction: np.ndarray = None
    sun: float = 2500.0
    sky: float = 700.0
    lamps: np.ndarray = None
    lamp_power: float = 250.0
    dark: float = 8.0


@dataclass
class Channels:
    """One scan's channels, destaggered (H, W).

    range_mm: uint32 millimetres, 0 = no return; signal float32 photons; reflectivity uint16
    0-255; near_ir uint16 counts.
    """

    range_mm: np.ndarray
    signal: np.ndarray
    reflectivity: np.ndarray
    near_ir: np.ndarray


def render_channels(
    hits,
    directions: np.ndarray,
    beam_origin_m: float,
    max_range: float,
    lighting: Lighting,
    rng: np.random.Generator,
    shade: np.ndarray | None = None,
    near_field_m: float = 0.0,
) -> Channels:
    """Apply the sensor model to ray hits.

    Args:
        hits: :class:`~lidarenh.sim.primitives.raycast.Hits` of the scan.
        directions: (H, W, 3) world ray directions.
        beam_origin_m: lidar origin to beam origin, added to every range (Ouster convention).
        max_range: rated range, metres.
        lighting: ambient light of the scene.
        rng: the sequence's random generator (noise).
        shade: (H, W) bool, surfaces the sun does not reach (:func:`sun_shadow`); None: none.
        near_field_m: the signal's near field r0 (m; 0: the inverse-square law at every range).
    """
    hit = np.isfinite(hits.distance)
    r = np.where(hit, hits.distance + beam_origin_m, 1.0)
    cos_i = np.clip(-np.einsum("hwk,hwk->hw", hits.normal, directions), 0.0, 1.0)
    albedo = hits.albedo
    retro = albedo > 1.0
    gain = np.where(retro, 1.0 + 20.0 * (albedo - 1.0), albedo)
    spread = np.maximum(r, near_field_m) ** 2  # r >= 0: the same bits as r**2 for r0 = 0
    expected = SIGNAL_GAIN * gain * np.where(retro, cos_i**0.2, cos_i) / spread
    p_detect = 1.0 / (1.0 + np.exp(-(expected - S_MIN) / S_SOFT))
    detected = (
        hit
        & (r <= max_range)
        & (albedo >= MIN_ALBEDO)
        & (cos_i >= MIN_COS)
        & (rng.random(hit.shape) < p_detect)
    )
    signal = np.where(detected, rng.poisson(np.minimum(expected, 1e6)), 0).astype(np.float64)
    signal = np.minimum(signal, 65535.0)
    sigma = (
        RANGE_NOISE_M + RANGE_NOISE_PER_M * r + RANGE_NOISE_SNR / np.sqrt(np.maximum(expected, 1.0))
    )
    noisy = r + sigma * rng.standard_normal(hit.shape)
    range_mm = np.where(detected, np.round(np.maximum(noisy, 0.001) * 1000.0), 0).astype(np.uint32)

    rel = np.where(detected, signal / np.maximum(expected, 1e-9), 0.0)
    diffuse = 100.0 * np.minimum(albedo, 1.0) * np.sqrt(cos_i)
    retro_value = 101.0 + 154.0 * np.clip((albedo - 1.0) / 1.5, 0.0, 1.0)
    refl = np.where(retro, retro_value, diffuse) * rel
    reflectivity = np.where(detected, np.clip(np.round(refl), 0, 255), 0).astype(np.uint16)

    ambient = _ambient(hits, directions, hit, lighting, shade)
    counts = rng.poisson(ambient) + READ_NOISE * rng.standard_normal(hit.shape)
    near_ir = np.clip(np.round(counts), 0, 65535).astype(np.uint16)
    return Channels(range_mm, signal.astype(np.float32), reflectivity, near_ir)


class _EveryPrimitive:
    """Culling that keeps every primitive (shadow rays start anywhere in the scene)."""

    def window(self, center: np.ndarray, radius: float) -> tuple[slice, slice]:
        return slice(None), slice(None)


def sun_shadow(primitives: list, hits, lighting: Lighting) -> np.ndarray | None:
    """Which hit surfaces face the sun but see it blocked by another object (shade).

    Args:
        primitives: the scene's primitives (as for cast_rays).
        hits: the scan's :class:`~lidarenh.sim.primitives.raycast.Hits`.
        lighting: the scene's light; indoors there is no sun and the answer is None.

    Returns:
        (H, W) bool, True in the shade; None indoors.
    """
    if not lighting.outdoor:
        return None
    sun = np.asarray(lighting.sun_direction, dtype=np.float64)
    facing = np.isfinite(hits.distance) & (hits.normal @ sun > 0.0)
    shade = np.zeros(hits.distance.shape, dtype=bool)
    if facing.any():
        origins = hits.point[facing] + SHADOW_BIAS_M * hits.normal[facing]  # (N, 3)
        directions = np.ascontiguousarray(np.broadcast_to(sun, origins.shape))
        towards_sun = cast_rays(primitives, origins[None], directions[None], _EveryPrimitive())
        shade[facing] = np.isfinite(towards_sun.distance[0])
    return shade


def _ambient(hits, directions: np.ndarray, hit: np.ndarray, light: Lighting,
             shade: np.ndarray | None = None) -> np.ndarray:
    """Expected near-IR counts per pixel (before noise); `shade` removes the direct sun."""
    a = np.minimum(hits.albedo, 1.0)
    n = hits.normal
    if light.outdoor:
        sun = np.clip(n @ np.asarray(light.sun_direction), 0.0, None)
        if shade is not None:
            sun = np.where(shade, 0.0, sun)
        surface = a * (light.sun * sun + light.sky * (0.6 + 0.4 * n[..., 2]))
        elevation = np.clip(directions[..., 2], -1.0, 1.0)
        glow = np.clip(directions @ np.asarray(light.sun_direction), 0.0, None) ** 8
        sky = light.sky * (2.2 - 1.2 * np.clip(elevation, 0.0, 1.0)) + light.sun * 0.8 * glow
        return light.dark + np.where(hit, surface, sky)
    total = np.zeros(hit.shape)
    px, py, pz = hits.point[..., 0], hits.point[..., 1], hits.point[..., 2]
    nx, ny, nz = n[..., 0], n[..., 1], n[..., 2]
    for lx, ly, lz in np.asarray(light.lamps).reshape(-1, 3):
        vx, vy, vz = lx - px, ly - py, lz - pz
        d2 = np.maximum(vx * vx + vy * vy + vz * vz, 0.25)
        cos_l = np.maximum(nx * vx + ny * vy + nz * vz, 0.0) / np.sqrt(d2)
        total += light.lamp_power * cos_l / d2
    return light.dark + np.where(hit, a * total, 0.0)
