"""Point-cloud quality of a super-resolved range image: Chamfer distance and flying points.

PSNR and MAE score pixels; a lidar user gets points. Both metrics here turn the super-resolved
range image and the real high-resolution one into xyz with the sensor's geometry (rays of the
real high-resolution scan, beam-origin offset included) and compare the clouds:

* ``chamfer_m``: symmetric Chamfer distance, metres: the mean over SR points of the distance to
  the nearest real point, plus the mean over real points of the distance to the nearest SR
  point, halved (so identical clouds give 0 and a cloud shifted by d gives about d).
* ``flying``: share of SR points farther than ``FLYING_ABS_M`` (0.1 m) AND farther than
  ``FLYING_REL`` (1 %) of their range from every real point: points in the air, typically
  between a foreground and a background surface.

The SR cloud is what a user receives (``lidarenh upsample``): every output pixel whose native
(low-resolution) pixel had a return, whether or not the real high-resolution pixel has one.
The real cloud is every valid high-resolution pixel. Nearest neighbours come from
scipy's cKDTree (exact); numpy in, floats out.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from lidarenh.sensor.geometry import SensorGeometry

FLYING_ABS_M = 0.1  # metres
FLYING_REL = 0.01  # fraction of the point's range


def range_points(range_m: np.ndarray, keep: np.ndarray, geometry: SensorGeometry) -> np.ndarray:
    """(N, 3) float64 sensor-frame points of the pixels of `range_m` where `keep` and range > 0.

    Args:
        range_m: (h, w) metres on the geometry's pixel grid; h <= H and w <= W (a top-left
            crop of the sensor's image, as crop_to_multiple makes).
        keep: (h, w) bool.
        geometry: the sensor whose rays the pixels are.
    """
    r = np.asarray(range_m, dtype=np.float64)
    h, w = r.shape
    if h > geometry.H or w > geometry.W:
        raise ValueError(f"a {h} x {w} image does not fit a {geometry.H} x {geometry.W} sensor")
    origins = geometry.ray_origins()[:h, :w]
    directions = geometry.ray_directions()[:h, :w]
    sel = np.asarray(keep, dtype=bool) & (r > 0)
    return origins[sel] + directions[sel] * (r[sel] - geometry.beam_origin_m)[:, None]


def cloud_scores(predicted: np.ndarray, real: np.ndarray) -> dict[str, float]:
    """Chamfer distance (m) and flying-point share of `predicted` (N, 3) against `real` (M, 3).

    Returns ``{"chamfer_m", "flying", "points"}``; NaN scores when either cloud is empty.
    Ranges for the 1 % rule are distances from the sensor-frame origin.
    """
    if len(predicted) == 0 or len(real) == 0:
        return {"chamfer_m": float("nan"), "flying": float("nan"), "points": len(predicted)}
    to_real, _ = cKDTree(real).query(predicted, workers=1)
    to_predicted, _ = cKDTree(predicted).query(real, workers=1)
    distance = np.linalg.norm(predicted, axis=1)
    flying = (to_real > FLYING_ABS_M) & (to_real > FLYING_REL * distance)
    return {
        "chamfer_m": float(0.5 * (to_real.mean() + to_predicted.mean())),
        "flying": float(flying.mean()),
        "points": int(len(predicted)),
    }


def scan_cloud_scores(
    predicted_m: np.ndarray,
    predicted_keep: np.ndarray,
    real_m: np.ndarray,
    real_valid: np.ndarray,
    geometry: SensorGeometry,
) -> dict[str, float]:
    """Cloud scores of one super-resolved scan on the real scan's pixel grid.

    Args:
        predicted_m: (h, w) super-resolved range, metres.
        predicted_keep: (h, w) bool, pixels the user receives (native pixel valid).
        real_m: (h, w) real high-resolution range, metres.
        real_valid: (h, w) bool, valid real pixels.
        geometry: the real high-resolution sensor.
    """
    predicted = range_points(predicted_m, predicted_keep, geometry)
    real = range_points(real_m, real_valid, geometry)
    return cloud_scores(predicted, real)
