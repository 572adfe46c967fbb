"""Spherical projection of an unorganized cloud of any spinning lidar into a lidar image.

Rows come from the ``ring`` field when the cloud has one, else from the elevation of each point
against beam altitudes fitted from the data (:mod:`lidarenh.sensor.beams`); columns come from
the azimuth. Pixel ``(r, c)`` holds the NEAREST of the points that fall into it, and
``point_index[r, c]`` says which point that is.

Without a ring field the pixel of a point is, by construction, exactly what
``projection.geometry.project(point)`` returns: row = nearest beam, column =
``rint(col) % W``. The geometry is a plain spherical one: zero beam azimuths, zero stagger,
identity beam-to-lidar and lidar-to-sensor transforms. With a ring field the row is the
ring's, which can differ from the nearest fitted beam for points smeared across beams (e.g. a
cloud whose origin is not exactly the sensor's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.beams import (
    estimate_beam_count,
    estimate_columns,
    fit_beam_altitudes,
    nearest_beam,
    point_elevation_deg,
)
from lidarenh.sensor.geometry import SensorGeometry


@dataclass
class Projection:
    """A cloud projected to an H x W image.

    Attributes:
        range: (H, W) float32 metres, 0 = no point.
        xyz: (H, W, 3) float32 metres, the kept point of each pixel, 0 where none.
        point_index: (H, W) int64 index of the kept point in the input cloud, -1 where none.
        geometry: the sensor geometry the pixels are defined by.
        signal: (H, W) float32 intensity of the kept point, when intensities were given.
    """

    range: np.ndarray
    xyz: np.ndarray
    point_index: np.ndarray
    geometry: SensorGeometry
    signal: np.ndarray | None = None

    def gather(self, values: np.ndarray) -> np.ndarray:
        """(H, W) float32 image of a per-point value (N,), 0 where a pixel has no point."""
        values = np.asarray(values).reshape(-1)
        valid = self.point_index >= 0
        out = np.zeros(self.point_index.shape, dtype=np.float32)
        out[valid] = values[self.point_index[valid]]
        return out


def spherical_geometry(altitude_deg: np.ndarray, columns: int, source: str,
                       frequency_hz: float = 10.0, model: str = "") -> SensorGeometry:
    """A :class:`SensorGeometry` with the given beams and no offsets, shifts or transforms."""
    altitude_deg = np.asarray(altitude_deg, dtype=np.float64)
    h = len(altitude_deg)
    return SensorGeometry(
        beam_altitude_deg=altitude_deg,
        beam_azimuth_deg=np.zeros(h),
        columns=columns,
        pixel_shift_by_row=np.zeros(h, dtype=np.int64),
        frequency_hz=frequency_hz,
        model=model or f"spinning lidar, {h} beams",
        source=source,
    )


def fit_geometry(
    xyz: np.ndarray | list[np.ndarray],
    *,
    ring: np.ndarray | list[np.ndarray] | None = None,
    rows: int | None = None,
    columns: int | None = 1024,
    frequency_hz: float = 10.0,
) -> SensorGeometry:
    """Spherical geometry whose beams are fitted to the points of one or more scans.

    Args:
        xyz: (N, 3) points of one scan, or a list of such arrays (a steadier fit).
        ring: (N,) ring of each point (or a list, as `xyz`): each beam is then one ring's
            median elevation; without it the beams are the teeth of the elevation histogram
            (:func:`lidarenh.sensor.beams.fit_beam_altitudes`).
        rows: beam count; None = ring.max() + 1, or estimated.
        columns: image width; None = estimated from the azimuth step (first scan).
        frequency_hz: rotation rate stored in the geometry.
    """
    scans = [np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in
             (xyz if isinstance(xyz, list | tuple) else [xyz])]
    rings = None
    if ring is not None:
        rings = [np.asarray(r, dtype=np.int64).reshape(-1) for r in
                 (ring if isinstance(ring, list | tuple) else [ring])]
    keeps = [np.isfinite(p).all(axis=1) & (np.abs(p).sum(axis=1) > 0) for p in scans]
    points = np.concatenate([p[k] for p, k in zip(scans, keeps, strict=True)])
    if len(points) == 0:
        raise LidarEnhError("cannot fit beam angles to a cloud with no valid points")
    elevation, ranges = point_elevation_deg(points), np.linalg.norm(points, axis=1)
    if rings is not None:
        ring_all = np.concatenate([r[k] for r, k in zip(rings, keeps, strict=True)])
        beams = rows or int(ring_all.max()) + 1
        altitude = np.sort(_ring_altitudes(elevation, ring_all, beams))[::-1]
        source = "ring field"
    else:
        beams = rows or estimate_beam_count(elevation, ranges)
        altitude = fit_beam_altitudes(elevation, beams, ranges_m=ranges)
        source = "fitted from point elevations"
    if columns is None:
        first = scans[0][keeps[0]]
        azimuth = np.arctan2(first[:, 1], first[:, 0])
        columns = estimate_columns(azimuth, nearest_beam(altitude, point_elevation_deg(first)))
    return spherical_geometry(altitude, columns, source, frequency_hz)


def project_unorganized(
    xyz: np.ndarray,
    *,
    ring: np.ndarray | None = None,
    rows: int | None = None,
    columns: int | None = 1024,
    geometry: SensorGeometry | None = None,
    intensity: np.ndarray | None = None,
    min_range: float = 0.0,
) -> Projection:
    """Project an unorganized cloud into a lidar image, keeping the nearest point per pixel.

    Args:
        xyz: (N, 3) points in the sensor frame, metres. Non-finite points and points at
            range <= `min_range` get no pixel.
        ring: (N,) beam number of each point, if the cloud has it (any numbering: rows are
            ordered by the rings' median elevation, top first).
        rows: number of beams; None = ring.max() + 1 with a ring, else estimated.
        columns: image width; None = estimated from the points per beam.
        geometry: use this geometry instead of fitting one (e.g. the one of the recording,
            so every scan has the same beams); `rows` and `columns` are then ignored.
        intensity: (N,) per-point intensity -> ``Projection.signal``.
        min_range: metres; nearer points (ego-vehicle hits) are dropped.

    Returns:
        :class:`Projection`.
    """
    xyz = np.asarray(xyz)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise LidarEnhError(f"expected points of shape (N, 3), found {xyz.shape}")
    p64 = xyz.astype(np.float64)
    norm = np.linalg.norm(p64, axis=1)
    valid = np.flatnonzero(np.isfinite(norm) & (norm > min_range))
    if valid.size == 0:
        raise LidarEnhError(f"cloud of {len(xyz)} points has no valid point beyond {min_range} m")
    if ring is not None:
        ring = np.asarray(ring).reshape(-1).astype(np.int64)
        if len(ring) != len(xyz) or ring.min() < 0:
            raise LidarEnhError(
                f"ring has {len(ring)} entries (min {ring.min()}), expected {len(xyz)} >= 0"
            )
    if geometry is None:
        geometry = fit_geometry(p64[valid], ring=None if ring is None else ring[valid],
                                rows=rows, columns=columns)
    h, w = geometry.H, geometry.W
    beam, col, rng = geometry.project(p64[valid])
    if ring is not None:
        # Each ring goes to the beam nearest its median elevation in this scan.
        ring_alt = _ring_altitudes(point_elevation_deg(p64[valid]), ring[valid],
                                   int(ring.max()) + 1)
        beam = nearest_beam(geometry.beam_altitude_deg, ring_alt)[ring[valid]]
    pixel = beam * w + np.rint(col).astype(np.int64) % w
    # Nearest return wins: sort by pixel, then range; keep the first of each pixel.
    order = np.lexsort((rng, pixel))
    first = np.r_[True, pixel[order][1:] != pixel[order][:-1]]
    win = order[first]
    point_index = np.full(h * w, -1, dtype=np.int64)
    range_image = np.zeros(h * w, dtype=np.float32)
    xyz_image = np.zeros((h * w, 3), dtype=np.float32)
    point_index[pixel[win]] = valid[win]
    range_image[pixel[win]] = rng[win]
    xyz_image[pixel[win]] = xyz[valid[win]]
    projection = Projection(
        range=range_image.reshape(h, w),
        xyz=xyz_image.reshape(h, w, 3),
        point_index=point_index.reshape(h, w),
        geometry=geometry,
    )
    if intensity is not None:
        projection.signal = projection.gather(np.asarray(intensity, dtype=np.float32))
    return projection


def _ring_altitudes(elevation: np.ndarray, ring: np.ndarray, h: int) -> np.ndarray:
    """(h,) median elevation (deg) of each ring's points; rings without points interpolated."""
    if ring.max() >= h:
        raise LidarEnhError(f"ring values reach {ring.max()} but the sensor has {h} beams")
    order = np.argsort(ring, kind="stable")
    rings, starts = np.unique(ring[order], return_index=True)
    groups = np.split(elevation[order], starts[1:])
    altitude = np.full(h, np.nan)
    altitude[rings] = [np.median(g) for g in groups]
    if len(rings) == 1:
        # One ring only: any spacing will do; 1 deg keeps rows distinct.
        return altitude[rings[0]] + rings[0] - np.arange(h, dtype=np.float64)
    return np.interp(np.arange(h), rings, altitude[rings])
