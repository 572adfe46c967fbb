"""Sensor geometry of an organized Ouster cloud recorded without its metadata.

ouster_example 2.x recordings (the TIERS datasets) carry no metadata topic. Everything the
images need can still be read from one scan:

1. whether the cloud is staggered: in a staggered cloud all beams of a column share one time
   `t` (and one encoder angle); in a destaggered one they do not;
2. the beam altitudes and azimuth offsets (:func:`lidarenh.sensor.stagger.fit_beam_angles`);
3. the nominal model, chosen by beam count and the fitted vertical field of view (OS0 90,
   OS1 45, OS2 22.5 degrees), which gives the beam-origin offset and lidar-to-sensor transform
   the angles are then refitted with (the height of that transform fitted to the data: units
   differ by a few mm, e.g. 38.2 mm on the lab bag's OS0 against the nominal 36.2 mm);
4. the per-row shift: exactly from the driver's range image when there is one, else implied
   by the fitted azimuths (smallest shift 0, as firmware 2.x wrote it); for a destaggered cloud
   from its per-point times.

The resulting geometry carries the FITTED azimuths (exact to ~1e-6 deg on the city bag), so its
xyz matches the driver's; the shifts are their rounding to whole columns.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lidarenh.sensor import stagger
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.models import FAMILIES

# Columns of a cloud whose beams lie further than this from their fitted azimuth (robust
# spread, in columns) are not Ouster measurement columns.
MAX_RESIDUAL_COLUMNS = 2.0
# A fitted lidar-to-sensor height further than this from the model's is not believed.
MAX_HEIGHT_OFFSET_M = 0.02


@dataclass
class GeometryEstimate:
    """What was estimated, and how (for `lidarenh info`).

    Attributes:
        geometry: the estimated sensor geometry.
        staggered: whether the cloud's columns are measurement columns.
        shift_method: how ``pixel_shift_by_row`` was found.
        azimuth_shift: (H,) the shift implied by the fitted azimuths, for comparison.
        residual_columns: spread of the points about the fitted beam azimuths, in columns.
        notes: sentences worth telling the user.
    """

    geometry: SensorGeometry
    staggered: bool
    shift_method: str
    azimuth_shift: np.ndarray
    residual_columns: float
    notes: list[str] = field(default_factory=list)

    @property
    def ouster_like(self) -> bool:
        """True when the columns follow Ouster's encoder convention."""
        return self.residual_columns <= MAX_RESIDUAL_COLUMNS


def choose_model(beams: int, fov_deg: float) -> str | None:
    """Nominal Ouster model for `beams` and a fitted vertical field of view, or None."""
    if beams not in (32, 64, 128) or fov_deg <= 0:
        return None
    family, nominal = min(FAMILIES.items(), key=lambda kv: abs(np.log(fov_deg / kv[1][0])))
    if abs(np.log(fov_deg / nominal[0])) > np.log(1.3):
        return None
    return f"{family}-{beams}"


def time_is_per_column(t: np.ndarray) -> bool:
    """True when every column's points share one time (staggered cloud, or no stagger)."""
    t = np.asarray(t, dtype=np.float64)
    step = np.median(np.abs(np.diff(t, axis=1)))
    spread = np.median(t.max(axis=0) - t.min(axis=0))
    return bool(spread <= 0.5 * step)


def looks_staggered(
    xyz: np.ndarray, valid: np.ndarray, t: np.ndarray | None = None
) -> bool | None:
    """Is this organized cloud staggered? None when its columns are not Ouster columns.

    Uses the per-point times when given (exact), else the beam azimuth fit: staggered clouds
    give azimuth offsets spreading over several columns, destaggered ones all about equal.
    """
    h, w = valid.shape
    if t is not None:
        return time_is_per_column(t)
    fit = stagger.fit_beam_angles(xyz, valid, np.broadcast_to(np.arange(w), (h, w)))
    if fit.residual_columns > MAX_RESIDUAL_COLUMNS:
        return None
    shift = stagger.shift_from_azimuths(fit.beam_azimuth_deg, w)
    return bool(shift.max() - shift.min() >= 2)


def estimate_geometry(
    xyz: np.ndarray,
    valid: np.ndarray,
    *,
    staggered: bool,
    t: np.ndarray | None = None,
    range_field: np.ndarray | None = None,
    range_image: np.ndarray | None = None,
    image_name: str = "range image",
    frequency_hz: float | None = None,
) -> GeometryEstimate:
    """Estimate the geometry of an organized cloud from one scan.

    Args:
        xyz: (H, W, 3) float points, metres, as published (sensor frame for Ouster drivers).
        valid: (H, W) bool returns.
        staggered: columns are measurement columns (True) or destaggered pixels (False).
        t: (H, W) per-point time from scan start, seconds, if the cloud has it.
        range_field: (H, W) the cloud's `range` field (any unit), staggered clouds only.
        range_image: (H, W) the driver's destaggered range image of the same scan.
        image_name: the image topic, for the notes.
        frequency_hz: rotation rate if known; else from `t`, else 10.
    """
    h, w = valid.shape
    notes: list[str] = []
    shift, method = _destaggered_shift(h, staggered, t)
    mcol = (np.arange(w)[None, :] - shift[:, None]) % w
    frame = _model_frame(xyz, valid, mcol, notes)
    fit = stagger.fit_beam_angles(xyz, valid, mcol, beam_to_lidar=frame.beam_to_lidar,
                                  lidar_to_sensor=frame.lidar_to_sensor)
    unseen = stagger.fill_unseen_beams(fit)
    if unseen:
        notes.append(f"{len(unseen)} beams had no returns in the first scan: their angles "
                     "are interpolated from the others")
    azimuth_shift = stagger.shift_from_azimuths(fit.beam_azimuth_deg, w)
    if staggered:
        shift, method = _staggered_shift(azimuth_shift, range_field, range_image, image_name,
                                         notes)
    geometry = SensorGeometry.from_beams(
        fit.beam_altitude_deg,
        fit.beam_azimuth_deg,
        w,
        shift=shift,
        beam_to_lidar=frame.beam_to_lidar,
        lidar_to_sensor=frame.lidar_to_sensor,
        frequency_hz=frequency_hz or _frequency_from_times(t, w) or 10.0,
        model=frame.name,
        source=f"estimated from the data (shift from {method}; model by beams and "
               f"{frame.fov:.1f} deg field of view)",
    )
    return GeometryEstimate(geometry, staggered, method, azimuth_shift, fit.residual_columns, notes)


@dataclass
class _ModelFrame:
    """The nominal model's beam origin and sensor frame the angles are fitted in."""

    beam_to_lidar: np.ndarray
    lidar_to_sensor: np.ndarray
    name: str
    fov: float


def _destaggered_shift(h: int, staggered: bool, t: np.ndarray | None):
    """(per-row shift, how it was found) before the angle fit: a destaggered cloud's from its
    point times; a staggered cloud's columns are measurement columns (shift 0 for now)."""
    if staggered:
        return np.zeros(h, dtype=np.int64), "point azimuths"
    if t is not None:
        return stagger.pixel_shift_from_timestamps(t), "point times"
    return (np.zeros(h, dtype=np.int64),
            "none (destaggered cloud without times: shift 0, azimuths absorb it)")


def _model_frame(xyz, valid, mcol, notes) -> _ModelFrame:
    """Rough fit in the usual Ouster sensor frame -> field of view -> nominal model, whose
    beam origin and lidar-to-sensor transform (height fitted to the data) the fit then uses."""
    h, w = valid.shape
    ouster_frame = SensorGeometry.from_model("os1-128").lidar_to_sensor
    every = slice(None, None, 8)  # an eighth of the columns is plenty for a model choice
    rough = stagger.fit_beam_angles(xyz[:, every], valid[:, every], mcol[:, every],
                                    lidar_to_sensor=ouster_frame, columns=w)
    stagger.fill_unseen_beams(rough)
    fov = float(np.ptp(rough.beam_altitude_deg))
    model = choose_model(h, fov)
    if model is None:
        notes.append(f"{h} beams over {fov:.1f} deg match no Ouster model: no beam offsets")
        return _ModelFrame(np.eye(4), np.eye(4), f"{h}-beam lidar", fov)
    nominal = SensorGeometry.from_model(model)
    lidar_to_sensor = nominal.lidar_to_sensor
    if abs(np.angle(np.exp(1j * np.deg2rad(rough.beam_azimuth_deg)).mean())) > np.pi / 2:
        lidar_to_sensor = np.eye(4)  # points already in the lidar frame (azimuths ~180 off)
        notes.append("the cloud is in the lidar frame (no lidar-to-sensor transform)")
    lidar_to_sensor = _fit_height(xyz, valid, mcol, nominal.beam_to_lidar, lidar_to_sensor,
                                  notes)
    return _ModelFrame(nominal.beam_to_lidar, lidar_to_sensor, nominal.model, fov)


def _staggered_shift(azimuth_shift, range_field, range_image, image_name, notes):
    """A staggered cloud's shift: exactly from the driver's range image when there is one,
    else the one the fitted azimuths imply."""
    if range_field is None or range_image is None:
        return azimuth_shift, "point azimuths"
    w = range_image.shape[1]
    from_image = stagger.pixel_shift_from_image(range_field, range_image)
    if not np.array_equal(from_image % w, azimuth_shift % w):
        notes.append(f"{image_name} and point azimuths disagree on the shift: the image's "
                     "is used")
    return from_image, f"{image_name} vs range field"


def _fit_height(xyz, valid, mcol, beam_to_lidar, lidar_to_sensor, notes) -> np.ndarray:
    """`lidar_to_sensor` with its height fitted to the data (units differ by a few mm)."""
    offset = stagger.fit_height_offset(
        xyz, valid, mcol, beam_to_lidar=beam_to_lidar, lidar_to_sensor=lidar_to_sensor
    )
    if not abs(offset) < MAX_HEIGHT_OFFSET_M:
        notes.append(f"lidar-to-sensor height fit gave {offset * 1e3:.1f} mm: kept the nominal")
        return lidar_to_sensor
    fitted = np.array(lidar_to_sensor, dtype=np.float64)
    fitted[2, 3] += offset
    if abs(offset) >= 5e-4:
        notes.append(f"lidar-to-sensor height fitted to {fitted[2, 3] * 1e3:.1f} mm "
                     f"(nominal {lidar_to_sensor[2, 3] * 1e3:.1f} mm)")
    return fitted


def _frequency_from_times(t: np.ndarray | None, w: int) -> float | None:
    """10 or 20 Hz from the span of the column times (seconds), or None without times."""
    if t is None:
        return None
    span = float(np.nanmax(t) - np.nanmin(t))
    if span <= 0:
        return None
    period = span * w / (w - 1)
    return min((10.0, 20.0), key=lambda hz: abs(np.log(period * hz)))
