"""Beam altitude angles of a spinning lidar, fitted from the elevations of its points.

Every beam of a spinning lidar sweeps a cone of constant elevation, so the histogram of point
elevations is a comb with one tooth per beam (spacing uniform or not: HDL-32E 1.33 deg,
HDL-64E two blocks of ~0.4 and ~0.5 deg, Hesai XT32 1 deg). The fit finds the teeth:

1. histogram the elevations in 0.02 deg bins, smooth lightly (sigma 0.04 deg);
2. take the ``beams`` most prominent local maxima at least ``min_separation_deg`` apart;
3. refine each to the centroid of the histogram mass within a quarter of the gap to its
   neighbours (sub-bin precision without being pulled by the next beam).

When fewer teeth than ``beams`` are visible (beams that hit the platform or see only sky
return nothing), the missing beams are taken to be the lowest ones and placed below the lowest
found beam at the median spacing. Near returns (< ``fit_min_range_m``) are left out of the fit:
ego-vehicle hits and any offset between the cloud origin and the sensor smear them.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

from lidarenh.errors import LidarEnhError

STANDARD_BEAMS = (16, 32, 64, 128)
_BIN_DEG = 0.02


def elevation_peaks(elevation_deg: np.ndarray, min_separation_deg: float = 0.1):
    """Peaks of the smoothed elevation histogram.

    Returns:
        centres (K,) float64 degrees (ascending) and prominences (K,) float64 (counts).
    """
    e = np.asarray(elevation_deg, dtype=np.float64)
    e = e[np.isfinite(e)]
    if e.size == 0:
        return np.empty(0), np.empty(0)
    edges = np.arange(e.min() - 0.5, e.max() + 0.5 + _BIN_DEG, _BIN_DEG)
    hist, _ = np.histogram(e, bins=edges)
    smooth = gaussian_filter1d(hist.astype(np.float64), sigma=2.0, mode="constant")
    distance = max(1, int(round(min_separation_deg / _BIN_DEG)))
    peaks, props = find_peaks(smooth, distance=distance, prominence=1e-9)
    centres = edges[peaks] + _BIN_DEG / 2
    return centres, props["prominences"]


def estimate_beam_count(elevation_deg: np.ndarray, ranges_m: np.ndarray | None = None) -> int:
    """The standard beam count (16, 32, 64 or 128) nearest, in log scale, to the number of
    elevation peaks of the farther half of the points (far points give the sharpest comb)."""
    e = np.asarray(elevation_deg, dtype=np.float64)
    if ranges_m is not None and len(ranges_m) == len(e) and len(e) > 100:
        e = e[ranges_m >= np.median(ranges_m)]
    centres, prominence = elevation_peaks(e)
    if len(centres) == 0:
        raise LidarEnhError("cannot estimate the beam count of a cloud with no valid points")
    # Tiny ripples on the flanks of a dense beam are not beams.
    found = int(np.sum(prominence >= 0.01 * prominence.max()))
    return min(STANDARD_BEAMS, key=lambda b: abs(np.log2(b) - np.log2(max(found, 1))))


def fit_beam_altitudes(
    elevation_deg: np.ndarray,
    beams: int,
    *,
    ranges_m: np.ndarray | None = None,
    fit_min_range_m: float = 1.0,
    min_separation_deg: float = 0.1,
) -> np.ndarray:
    """Fit `beams` beam altitudes to point elevations.

    Args:
        elevation_deg: (N,) elevation of each point, degrees.
        beams: number of beams to fit.
        ranges_m: (N,) range of each point; points nearer than `fit_min_range_m` are ignored
            (unless that leaves too few points).
        fit_min_range_m: near-return cut-off, metres.
        min_separation_deg: smallest spacing between two beams.

    Returns:
        (beams,) float64 altitudes in degrees, descending (row 0 = top beam).
    """
    e = np.asarray(elevation_deg, dtype=np.float64)
    if ranges_m is not None:
        far = np.asarray(ranges_m) >= fit_min_range_m
        if far.sum() >= max(10 * beams, 0.2 * len(e)):
            e = e[far]
    e = e[np.isfinite(e)]
    if beams < 1 or e.size < beams:
        raise LidarEnhError(f"cannot fit {beams} beams to a cloud of {e.size} valid points")
    centres, prominence = elevation_peaks(e, min_separation_deg)
    if len(centres) > beams:
        centres = np.sort(centres[np.argsort(prominence)[::-1][:beams]])
    centres = _refine(e, centres)
    if len(centres) < beams:
        gaps = np.diff(centres)
        step = float(np.median(gaps)) if len(gaps) else 1.0
        extra = centres[0] - step * np.arange(beams - len(centres), 0, -1)
        centres = np.concatenate([extra, centres])
    return centres[::-1].copy()


def _refine(e: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Centroid of the elevations within a quarter gap of each centre (ascending input)."""
    if len(centres) < 2:
        return centres
    gaps = np.diff(centres)
    half = 0.25 * np.minimum(np.r_[gaps[0], gaps], np.r_[gaps, gaps[-1]])
    e = np.sort(e)
    lo = np.searchsorted(e, centres - half)
    hi = np.searchsorted(e, centres + half)
    cumsum = np.r_[0.0, np.cumsum(e)]
    counts = hi - lo
    refined = np.where(counts > 0, (cumsum[hi] - cumsum[lo]) / np.maximum(counts, 1), centres)
    return np.sort(refined)


def persistent_rings(
    elevations_deg: list[np.ndarray],
    ranges_m: list[np.ndarray],
    *,
    beams: int | None = None,
    min_range_m: float = 2.0,
    share: float = 0.4,
    min_separation_deg: float = 0.3,
) -> np.ndarray:
    """Beam altitudes: the elevation peaks that recur in many scans of a recording.

    One scan's comb has spurious teeth where its points are not seen from one origin (a
    hand-held sensor turning during the sweep, near returns); the sensor's rings recur in
    most scans at the same elevation while the spurious teeth wander. Each scan's prominent
    peaks (at least a tenth of its 90th-percentile prominence) are pooled, and a ring is a
    place where at least `share` of the scans have one, within ~0.1 deg.

    Args:
        elevations_deg: per scan, (N,) elevation of each valid point, degrees.
        ranges_m: per scan, (N,) range of each point; nearer than `min_range_m` is left out.
        beams: the ring count when it is known: the `beams` places most scans agree on (any
            place a twentieth of the scans have a peak at is a candidate); when fewer are
            found, the missing ones go below the lowest at the median gap (as
            :func:`fit_beam_altitudes`).

    Returns:
        (K,) float64 ring altitudes, degrees, descending; K = the rings found (`beams`).
    """
    peaks = []
    for e, r in zip(elevations_deg, ranges_m, strict=True):
        far = np.asarray(e)[np.asarray(r) > min_range_m]
        centres, prominence = elevation_peaks(far if far.size > 100 else e, min_separation_deg)
        if len(centres):
            peaks.append(centres[prominence >= 0.1 * np.percentile(prominence, 90)])
    if not peaks:
        return np.empty(0)
    pooled = np.concatenate(peaks)
    edges = np.arange(pooled.min() - 1.0, pooled.max() + 1.0 + _BIN_DEG, _BIN_DEG)
    hist, _ = np.histogram(pooled, bins=edges)
    sigma = 5.0  # bins: 0.1 deg, the wander of one ring's peak between scans
    # smoothed counts scaled so one scan's peak adds ~1 at its centre
    votes = gaussian_filter1d(hist.astype(np.float64), sigma, mode="constant")
    votes *= np.sqrt(2 * np.pi) * sigma
    least = share if beams is None else 0.05
    found, props = find_peaks(votes, height=least * len(peaks),
                              distance=max(1, int(round(min_separation_deg / _BIN_DEG))))
    if beams is not None and len(found) > beams:
        found = np.sort(found[np.argsort(props["peak_heights"])[::-1][:beams]])
    centres = _refine(pooled, edges[found] + _BIN_DEG / 2)
    if beams is not None and 0 < len(centres) < beams:
        step = float(np.median(np.diff(centres))) if len(centres) > 1 else 1.0
        centres = np.concatenate([centres[0] - step * np.arange(beams - len(centres), 0, -1),
                                  centres])
    return centres[::-1].copy()
