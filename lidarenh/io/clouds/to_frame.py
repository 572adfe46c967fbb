"""Turn one structured point cloud (fields by name) into a destaggered `LidarFrame`.

Two shapes of cloud reach here: ORGANIZED Ouster clouds (H x W, either destaggered as
ouster-ros >= 0.10 writes them, or staggered as ouster_example 2.x did), where every pixel's
source point is known exactly; and UNORGANIZED clouds of any spinning lidar, which go through
the spherical projection of :mod:`lidarenh.sensor.projection`.

Channels come from the cloud's own fields (the driver's image topics are auto-exposed and
square-rooted): ``intensity``/``signal`` -> signal, ``ambient``/``near_ir``/``noise`` ->
near-IR, ``reflectivity`` -> reflectivity. A channel without a field is None.
"""

from __future__ import annotations

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.io.frame import LidarFrame
from lidarenh.sensor import pixel_kernels
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.layers import project_returns
from lidarenh.sensor.projection import plain_elevation, project_unorganized

# channel -> candidate field names, first match wins
CHANNEL_FIELDS = {
    "signal": ("signal", "intensity"),
    "near_ir": ("near_ir", "ambient", "noise"),
    "reflectivity": ("reflectivity", "reflec"),
}
TIME_FIELDS = ("t", "time", "timestamp", "offset_time", "time_offset")
RING_FIELDS = ("ring", "channel", "laser_id", "line")


def find_field(names: tuple[str, ...], candidates: tuple[str, ...]) -> str | None:
    """The first of `candidates` among the cloud's field `names`, or None."""
    return next((c for c in candidates if c in names), None)


def channel_fields(names: tuple[str, ...]) -> dict[str, str | None]:
    """channel -> the field it is read from (None when the cloud lacks it)."""
    return {channel: find_field(names, options) for channel, options in CHANNEL_FIELDS.items()}


def require_xyz(cloud: np.ndarray, where: str) -> None:
    """Raise unless the structured cloud has x, y and z fields."""
    names = cloud.dtype.names or ()
    if any(n not in names for n in "xyz"):
        raise LidarEnhError(
            f"{where}: expected a point cloud with x, y and z fields, found fields "
            f"{', '.join(names) or 'none'}"
        )


def cloud_xyz(cloud: np.ndarray, where: str) -> np.ndarray:
    """(..., 3) float32 x, y, z of a structured cloud; raises when a coordinate is missing."""
    require_xyz(cloud, where)
    return np.stack([cloud["x"], cloud["y"], cloud["z"]], axis=-1).astype(np.float32,
                                                                          copy=False)


def native(values: np.ndarray) -> np.ndarray:
    """`values` in the machine's byte order (a big-endian PointCloud2's fields are not; the
    compiled loops take native arrays only)."""
    return values if values.dtype.isnative else values.astype(values.dtype.newbyteorder("="))


def range_field_m(cloud: np.ndarray) -> np.ndarray | None:
    """The cloud's ``range`` field in metres (integer fields are mm, as Ouster writes them)."""
    if "range" not in (cloud.dtype.names or ()):
        return None
    values = cloud["range"]
    scale = 1e-3 if values.dtype.kind in "iu" else 1.0
    return values.astype(np.float64) * scale


def times_s(values: np.ndarray) -> np.ndarray:
    """Per-point time field -> float64 seconds (integer fields are ns, float fields seconds)."""
    scale = 1e-9 if values.dtype.kind in "iu" else 1.0
    return values.astype(np.float64) * scale


def returns_mask(xyz: np.ndarray, range_m: np.ndarray | None) -> np.ndarray:
    """True where a point is a return: finite, not at the origin, and range > 0 if known."""
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    # isfinite(x + y + z) is one pass instead of three; a NaN or inf anywhere propagates.
    valid = np.isfinite(x + y + z) & ((x != 0) | (y != 0) | (z != 0))
    if range_m is not None:
        valid &= range_m > 0
    return valid


def organized_frame(
    cloud: np.ndarray,
    geometry: SensorGeometry,
    *,
    staggered: bool,
    stamp_ns: int,
    source: str = "",
    index: int = 0,
) -> LidarFrame:
    """LidarFrame of an organized Ouster cloud.

    Args:
        cloud: (H, W) structured array; x, y, z in metres (NaN or 0 = no return), optional
            `range` (u32 mm), `t` (u32 ns from scan start) and channel fields.
        geometry: the sensor, H x W as the cloud; its shifts say which point each pixel is.
        staggered: True when cloud column j is measurement column j (ouster_example 2.x),
            False when the cloud is already destaggered (ouster-ros >= 0.10).
        stamp_ns: the cloud's header stamp.

    Returns:
        A LidarFrame whose pixel (r, c) holds source point ``r*W + (c - shift[r]) % W``
        (staggered) or ``r*W + c`` (destaggered); ``point_index`` is -1 where there is no return.
        ``points`` is the source cloud, flattened, with its original fields (a view of the
        message's data, read-only when that is).
    """
    _check_organized(cloud, geometry, source)
    flat = np.ascontiguousarray(cloud).reshape(-1)  # a view unless rows were padded
    src = organized_sources(geometry, staggered)
    pixels = _PixelFields(flat, src, gather=staggered)
    xyz = pixels.xyz()
    rng = pixels.range_m()
    valid = returns_mask(xyz, rng)
    if rng is None:  # reported range = distance from the beam origin + origin offset
        rng = np.linalg.norm(xyz - geometry.ray_origins(), axis=-1) + geometry.beam_origin_m
    xyz[~valid] = 0.0
    channels = {
        channel: None if name is None else pixels.field(name).astype(np.float32)
        for channel, name in channel_fields(flat.dtype.names or ()).items()
    }
    return LidarFrame(
        range=np.where(valid, rng, 0.0).astype(np.float32),
        xyz=xyz,
        point_index=np.where(valid, src, -1).astype(np.int64),
        timestamps=_organized_column_times(cloud, geometry, staggered),
        stamp_ns=int(stamp_ns),
        geometry=geometry,
        source=source,
        index=index,
        points=flat,
        **channels,
    )


def _check_organized(cloud: np.ndarray, geometry: SensorGeometry, source: str) -> None:
    """Raise unless `cloud` is H x W for `geometry` and has x, y and z fields."""
    h, w = geometry.H, geometry.W
    where = source or "cloud"
    if cloud.shape != (h, w):
        raise LidarEnhError(f"{where}: expected an organized {h} x {w} cloud for this sensor, "
                            f"found {cloud.shape[0]} x {cloud.shape[1]}")
    names = cloud.dtype.names or ()
    if any(n not in names for n in "xyz"):
        raise LidarEnhError(f"{where}: expected a point cloud with x, y and z "
                            f"fields, found fields {', '.join(names) or 'none'}")


def organized_sources(geometry: SensorGeometry, staggered: bool) -> np.ndarray:
    """(H, W) int64 index of the flat cloud point each destaggered pixel shows:
    ``r*W + (c - shift[r]) % W`` for a staggered cloud, ``r*W + c`` for a destaggered one."""
    rows = np.arange(geometry.H)[:, None] * geometry.W
    if staggered:
        return rows + geometry.measurement_columns()
    return rows + np.arange(geometry.W)[None, :]


class _PixelFields:
    """Fields of a flat organized cloud as (H, W) destaggered images (pixel -> `src` point)."""

    def __init__(self, flat: np.ndarray, src: np.ndarray, gather: bool):
        # a destaggered cloud's pixels are its points in order: a reshape (a view), no gather
        self.flat, self.src, self.shape, self.gather = flat, src, src.shape, gather

    def field(self, name: str) -> np.ndarray:
        values = self.flat[name]
        return values[self.src] if self.gather else values.reshape(self.shape)

    def xyz(self) -> np.ndarray:
        """(H, W, 3) float32 metres."""
        xyz = np.empty((*self.shape, 3), dtype=np.float32)
        for axis, name in enumerate("xyz"):
            xyz[..., axis] = self.field(name)
        return xyz

    def range_m(self) -> np.ndarray | None:
        """(H, W) the cloud's `range` field in metres (integer fields are mm), or None."""
        if "range" not in (self.flat.dtype.names or ()):
            return None
        values = self.field("range")
        return values * (1e-3 if values.dtype.kind in "iu" else 1.0)


def _organized_column_times(cloud: np.ndarray, geometry: SensorGeometry, staggered: bool):
    """(W,) float64 seconds from scan start per MEASUREMENT column."""
    name = find_field(cloud.dtype.names or (), TIME_FIELDS)
    if name is None:
        return nominal_column_times(geometry)
    t = times_s(cloud[name])
    t_by_measurement = t if staggered else geometry.stagger(t)  # (H, W), column = m
    # Every beam of a column fires at once; max ignores drivers that zero t for no-returns.
    return t_by_measurement.max(axis=0)


def nominal_column_times(geometry: SensorGeometry) -> np.ndarray:
    """(W,) float64 seconds: column m at m / (W * frequency), for clouds without a time field."""
    return np.arange(geometry.W, dtype=np.float64) / (geometry.W * geometry.frequency_hz)


def unorganized_frame(
    cloud: np.ndarray,
    *,
    geometry: SensorGeometry | None = None,
    rows: int | None = None,
    columns: int = 1024,
    stamp_ns: int,
    source: str = "",
    index: int = 0,
) -> LidarFrame:
    """LidarFrame of an unorganized cloud by spherical projection (rows from ring or elevation).

    Args:
        cloud: (N,) structured array with x, y, z (m) and any of ring, t/time, intensity,
            ambient/noise, reflectivity.
        geometry: a geometry fitted on an earlier scan of the same recording, so all frames
            share one image grid; None fits it from this scan.
        rows, columns: image size when `geometry` is None (rows default: ring count / fit).

    Returns:
        LidarFrame with ``point_index`` into `cloud`; channels gathered through it.
    """
    flat = np.ascontiguousarray(cloud).reshape(-1)
    require_xyz(flat, source)
    names = flat.dtype.names or ()
    ring_name = find_field(names, RING_FIELDS)
    fields = channel_fields(names)
    if geometry is not None and ring_name is None and "range" not in names \
            and plain_elevation(geometry):
        # the usual unorganized file: the returns split once, the signal filled with the rest
        proj = _project_returns(flat, geometry, fields["signal"], source, index)
    else:
        proj = _project_cloud(flat, geometry, ring_name, rows, columns, source, index)
    point_index = proj.point_index
    # a channel by one gather of its field (0 where a pixel has no point)
    channels = {}
    for channel, name in fields.items():
        if channel == "signal" and proj.signal is not None:
            channels[channel] = proj.signal
        else:
            channels[channel] = None if name is None else proj.gather(native(flat[name]))
    geo = proj.geometry
    return LidarFrame(
        range=proj.range.astype(np.float32, copy=False),
        xyz=proj.xyz.astype(np.float32, copy=False),
        point_index=point_index,
        timestamps=_unorganized_column_times(flat, point_index, geo),
        stamp_ns=int(stamp_ns),
        geometry=geo,
        source=source,
        index=index,
        points=flat,
        second_index=proj.second_index,
        **channels,
    )


def _project_returns(flat, geometry, signal_name, source, index):
    """:func:`project_returns` of a structured cloud (no ring or range field)."""
    signal = np.empty(0, np.float32) if signal_name is None else native(flat[signal_name])
    if signal.ndim != 1:  # a sub-array field: gathered as before
        signal = np.empty(0, np.float32)
    returns = pixel_kernels.split_returns(*(native(flat[n]) for n in "xyz"), signal)
    if returns[0].size < 2:
        raise LidarEnhError(f"{source or 'cloud'}: scan {index} has no valid point")
    return project_returns(geometry, returns, where=source or "cloud")


def _project_cloud(flat, geometry, ring_name, rows, columns, source, index):
    """:func:`project_unorganized` of a structured cloud (any fields, any geometry)."""
    # Every point stays in place (non-returns as NaN): the file order can say the rings.
    points, keep = pixel_kernels.cloud_points(*(native(flat[n]) for n in "xyz"))
    range_m = range_field_m(flat)
    if range_m is not None:
        measured = range_m > 0
        points[~measured] = np.nan
        keep &= measured
    if not keep.any():
        raise LidarEnhError(f"{source or 'cloud'}: scan {index} has no valid point")
    ring = None if ring_name is None else flat[ring_name].astype(np.int64)
    return project_unorganized(points, ring=ring, rows=rows, columns=columns,
                               geometry=geometry, where=source or "cloud", returns=keep)


def _unorganized_column_times(flat: np.ndarray, point_index: np.ndarray, geometry) -> np.ndarray:
    """(W,) float64 seconds from the scan's first point: mean time of each column's points.

    The mean is taken on the circle of one revolution: the column where the scan starts and
    ends holds points of both ends (t ~ 0 and t ~ period), whose plain mean would be mid-scan.
    Columns without a point are interpolated; without a time field, nominal times.
    """
    name = find_field(flat.dtype.names or (), TIME_FIELDS)
    if name is None:
        return nominal_column_times(geometry)
    t = times_s(flat[name])
    finite = np.isfinite(t)
    if not finite.any() or np.ptp(t[finite]) <= 0:
        return nominal_column_times(geometry)
    t = t - t[finite].min()  # absolute (Hesai) or relative (Velodyne, Ouster) -> from scan start
    w = geometry.W
    span = float(t[finite].max())
    period = span * (1.0 + 1.0 / w)  # the last column fires one column before the next scan
    hit = point_index >= 0
    cols = np.broadcast_to(np.arange(w), point_index.shape)[hit]
    phase = np.exp(2j * np.pi * t[point_index[hit]] / period)
    sums = np.bincount(cols, weights=phase.real, minlength=w) + 1j * np.bincount(
        cols, weights=phase.imag, minlength=w
    )
    have = np.abs(sums) > 0
    if not have.any():
        return nominal_column_times(geometry)
    mean = np.clip(np.angle(sums[have]) % (2 * np.pi) * period / (2 * np.pi), 0.0, span)
    return np.interp(np.arange(w), np.flatnonzero(have), mean).astype(np.float64)
