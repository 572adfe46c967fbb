"""`SensorGeometry`: beam angles, column stagger and beam-origin offsets of a spinning lidar.

Conventions follow Ouster's sensor documentation (the same maths as ouster-sdk's XYZ look-up
table), so the xyz made here matches the driver's point clouds:

* Measurement column ``m`` in [0, W) fires at encoder angle ``theta_e = 2*pi * (1 - m / W)``.
* Beam ``r`` points at azimuth ``theta_e - beam_azimuth[r]`` and elevation ``beam_altitude[r]``.
* The beam starts at the beam origin: ``bt_x * (cos theta_e, sin theta_e, 0) + (0, 0, bt_z)``
  in the lidar frame, where ``bt_x``/``bt_z`` come from ``beam_to_lidar_transform`` (or from
  ``lidar_origin_to_beam_origin_mm`` in legacy metadata). Reported range includes the distance
  ``n = sqrt(bt_x**2 + bt_z**2)`` from the lidar origin to the beam origin, so a return at range
  ``R`` lies at ``origin + direction * (R - n)``.
* ``lidar_to_sensor`` maps lidar-frame points to the sensor frame the driver publishes.
* Destaggered image column ``c`` of row ``r`` holds measurement column
  ``m = (c - pixel_shift_by_row[r]) mod W``.

All lengths are metres here (metadata millimetres are converted on reading).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.sensor.elevation import nearest_ring
from lidarenh.sensor.models import nominal_fields
from lidarenh.sensor.ouster_json import metadata_fields, shifts_from_azimuth


@dataclass
class SensorGeometry:
    """Geometry of a spinning lidar with H beams and W columns per revolution.

    Attributes:
        beam_altitude_deg: (H,) float64 elevation of each beam, degrees, row 0 = top.
        beam_azimuth_deg: (H,) float64 azimuth offset of each beam, degrees (Ouster sign).
        columns: W, measurement columns per revolution.
        pixel_shift_by_row: (H,) int64 destagger shift of each row, in columns.
        beam_to_lidar: (4, 4) float64, metres: beam origin in the lidar frame (x = radius of
            the beam-origin circle, z = height).
        lidar_to_sensor: (4, 4) float64, metres: lidar frame -> published sensor frame.
        frequency_hz: rotation rate (10 or 20).
        model: product line, e.g. ``"OS-1-128"``; free text for non-Ouster sensors.
        column_window: (first, last) valid measurement columns, inclusive.
        source: where the geometry came from (metadata path, topic, ``"model table"``,
            ``"estimated"``).
        rows_from: how an unorganized cloud's point finds its row (a method name of
            :mod:`lidarenh.sensor.rings`: ring field, firing order, elevation rings); "" = the
            nearest beam by elevation, as for every organized sensor.
    """

    beam_altitude_deg: np.ndarray
    beam_azimuth_deg: np.ndarray
    columns: int
    pixel_shift_by_row: np.ndarray
    beam_to_lidar: np.ndarray = field(default_factory=lambda: np.eye(4))
    lidar_to_sensor: np.ndarray = field(default_factory=lambda: np.eye(4))
    frequency_hz: float = 10.0
    model: str = ""
    column_window: tuple[int, int] | None = None
    source: str = ""
    rows_from: str = ""

    def __post_init__(self) -> None:
        self.beam_altitude_deg = np.asarray(self.beam_altitude_deg, dtype=np.float64).reshape(-1)
        self.beam_azimuth_deg = np.asarray(self.beam_azimuth_deg, dtype=np.float64).reshape(-1)
        self.pixel_shift_by_row = np.asarray(self.pixel_shift_by_row, dtype=np.int64).reshape(-1)
        self.beam_to_lidar = np.asarray(self.beam_to_lidar, dtype=np.float64).reshape(4, 4)
        self.lidar_to_sensor = np.asarray(self.lidar_to_sensor, dtype=np.float64).reshape(4, 4)
        self.columns = int(self.columns)
        h = len(self.beam_altitude_deg)
        if h == 0 or self.columns <= 0:
            raise LidarEnhError(
                f"sensor geometry needs beams and columns, found {h} x {self.columns}"
            )
        for name in ("beam_azimuth_deg", "pixel_shift_by_row"):
            if len(getattr(self, name)) != h:
                raise LidarEnhError(
                    f"sensor geometry: {name} has {len(getattr(self, name))} entries, "
                    f"expected one per beam ({h})"
                )
        if self.column_window is None:
            self.column_window = (0, self.columns - 1)
        self._cache: dict[str, np.ndarray] = {}

    # --- sizes -----------------------------------------------------------------------------
    @property
    def H(self) -> int:  # noqa: N802 - the field's own name
        """Number of beams (image rows)."""
        return len(self.beam_altitude_deg)

    @property
    def W(self) -> int:  # noqa: N802
        """Number of columns."""
        return self.columns

    @property
    def beam_origin_m(self) -> float:
        """Distance from the lidar origin to the beam origin, metres (included in range)."""
        return float(np.hypot(self.beam_to_lidar[0, 3], self.beam_to_lidar[2, 3]))

    @property
    def is_staggered(self) -> bool:
        """True when rows have different shifts (destaggering changes the image)."""
        return bool(np.any(self.pixel_shift_by_row != self.pixel_shift_by_row[0]))

    # --- stagger ---------------------------------------------------------------------------
    def measurement_columns(self) -> np.ndarray:
        """(H, W) int64 measurement column of each destaggered pixel."""
        if "mcol" not in self._cache:
            c = np.arange(self.W)[None, :]
            self._cache["mcol"] = (c - self.pixel_shift_by_row[:, None]) % self.W
        return self._cache["mcol"]

    def destagger(self, staggered: np.ndarray) -> np.ndarray:
        """Staggered (H, W, ...) array -> destaggered; pixel (r, c) <- (r, (c - shift[r]) % W)."""
        rows = np.arange(self.H)[:, None]
        return staggered[rows, self.measurement_columns()]

    def stagger(self, destaggered: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`destagger`."""
        out = np.empty_like(destaggered)
        rows = np.arange(self.H)[:, None]
        out[rows, self.measurement_columns()] = destaggered
        return out

    # --- rays and xyz ----------------------------------------------------------------------
    def encoder_angles(self) -> np.ndarray:
        """(H, W) float64 encoder angle (rad) at which each destaggered pixel was measured."""
        return 2.0 * np.pi * (1.0 - self.measurement_columns() / self.W)

    def ray_directions(self) -> np.ndarray:
        """(H, W, 3) float64 unit direction of each destaggered pixel's beam, sensor frame."""
        if "dir" not in self._cache:
            enc = self.encoder_angles()
            az = enc - np.deg2rad(self.beam_azimuth_deg)[:, None]
            alt = np.deg2rad(self.beam_altitude_deg)[:, None]
            d = np.stack(
                [
                    np.cos(az) * np.cos(alt),
                    np.sin(az) * np.cos(alt),
                    np.broadcast_to(np.sin(alt), az.shape),
                ],
                axis=-1,
            )
            self._cache["dir"] = d @ self.lidar_to_sensor[:3, :3].T
        return self._cache["dir"]

    def ray_origins(self) -> np.ndarray:
        """(H, W, 3) float64 beam origin of each destaggered pixel, sensor frame, metres."""
        if "origin" not in self._cache:
            enc = self.encoder_angles()
            bx, bz = self.beam_to_lidar[0, 3], self.beam_to_lidar[2, 3]
            o = np.stack([bx * np.cos(enc), bx * np.sin(enc), np.full_like(enc, bz)], axis=-1)
            self._cache["origin"] = o @ self.lidar_to_sensor[:3, :3].T + self.lidar_to_sensor[:3, 3]
        return self._cache["origin"]

    def xyz(self, range_m: np.ndarray) -> np.ndarray:
        """Points of a destaggered range image.

        Args:
            range_m: (H, W) range in metres, 0 = no return.

        Returns:
            (H, W, 3) float32 xyz in the sensor frame, metres; 0 where range is 0.
        """
        r = np.asarray(range_m, dtype=np.float64)
        if r.shape != (self.H, self.W):
            raise LidarEnhError(
                f"range image of shape {r.shape} does not fit a {self.H} x {self.W} sensor"
            )
        pts = self.ray_origins() + self.ray_directions() * (r - self.beam_origin_m)[..., None]
        pts[r <= 0] = 0.0
        return pts.astype(np.float32)

    # --- projection ------------------------------------------------------------------------
    def project(
        self, points: np.ndarray, iterations: int = 3, rows: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Project sensor-frame points to destaggered pixels.

        Inverts :meth:`xyz`: the beam-origin offset is accounted for by a few fixed-point
        iterations, which converge to well below a pixel for points beyond a few centimetres.

        Args:
            points: (N, 3) sensor-frame points, metres.
            rows: (N,) int64 beam of each point when known otherwise (a ring field, the
                firing order); None = the beam nearest each point's elevation.

        Returns:
            rows (N,) int64 nearest beam, cols (N,) float64 destaggered column in [0, W),
            ranges (N,) float64 the range the sensor would report for the point.
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if rows is not None and self._plain_spherical():
            return self._project_known_rows(p, np.asarray(rows, dtype=np.int64))
        rot, t = self.lidar_to_sensor[:3, :3], self.lidar_to_sensor[:3, 3]
        pl = (p - t) @ rot  # lidar frame: R^T (p - t)
        bx, bz = self.beam_to_lidar[0, 3], self.beam_to_lidar[2, 3]
        alt = np.deg2rad(self.beam_altitude_deg)
        az = np.deg2rad(self.beam_azimuth_deg)
        theta_e = np.arctan2(pl[:, 1], pl[:, 0])
        if bx == 0 and bz == 0:
            iterations = 1  # rays start at the lidar origin: nothing to iterate on
        known = rows is not None
        rows = np.asarray(rows, dtype=np.int64) if known else np.zeros(len(p), dtype=np.int64)
        for _ in range(max(1, iterations)):
            origin = np.stack(
                [bx * np.cos(theta_e), bx * np.sin(theta_e), np.full_like(theta_e, bz)], -1
            )
            v = pl - origin
            if not known:
                elev = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
                rows = nearest_ring(alt, elev)
            theta_e = np.arctan2(v[:, 1], v[:, 0]) + az[rows]
        origin = np.stack(
            [bx * np.cos(theta_e), bx * np.sin(theta_e), np.full_like(theta_e, bz)], -1
        )
        ranges = np.linalg.norm(pl - origin, axis=1) + self.beam_origin_m
        mcol = np.mod((2.0 * np.pi - theta_e) * self.W / (2.0 * np.pi), self.W)
        cols = np.mod(mcol + self.pixel_shift_by_row[rows], self.W)
        return rows, cols, ranges

    def _plain_spherical(self) -> bool:
        """No transforms, no beam-origin offset, no stagger: rays from the origin."""
        if "plain" not in self._cache:
            self._cache["plain"] = np.array(
                np.array_equal(self.lidar_to_sensor, np.eye(4))
                and np.array_equal(self.beam_to_lidar, np.eye(4))
                and not self.pixel_shift_by_row.any())
        return bool(self._cache["plain"])

    def _project_known_rows(self, p: np.ndarray, rows: np.ndarray):
        """:meth:`project` of a plain spherical geometry with rows given, in float32 (the
        precision of the points of every cloud file): the arithmetic of the unorganized
        projection (:meth:`plain_columns`), so its pixels are found again exactly."""
        p32 = np.asarray(p, dtype=np.float32)
        x, y, z = p32[:, 0], p32[:, 1], p32[:, 2]
        cols = self.plain_columns(np.arctan2(y, x), rows)
        return rows, cols.astype(np.float64), np.sqrt(x * x + y * y + z * z).astype(np.float64)

    def plain_columns(self, azimuth_rad: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """(N,) float32 destaggered column in [0, W) of points at `azimuth_rad` (float32, in
        [-pi, pi]) on beams `rows` of a plain spherical geometry (no shift, no transforms):
        ``((2 pi - azimuth - beam azimuth) W / 2 pi) mod W`` (lidarenh.sensor.kernels)."""
        from lidarenh.sensor import kernels

        if "phase32" not in self._cache:
            self._cache["phase32"] = np.deg2rad(self.beam_azimuth_deg).astype(np.float32)
        return kernels.plain_columns(np.asarray(azimuth_rad, dtype=np.float32),
                                     np.asarray(rows, dtype=np.int64), self._cache["phase32"],
                                     self.W)

    # --- constructors ----------------------------------------------------------------------
    @classmethod
    def from_beams(
        cls,
        altitude_deg: np.ndarray,
        azimuth_deg: np.ndarray | None,
        columns: int,
        *,
        shift: np.ndarray | None = None,
        beam_to_lidar: np.ndarray | None = None,
        lidar_to_sensor: np.ndarray | None = None,
        frequency_hz: float = 10.0,
        model: str = "",
        source: str = "",
        column_window: tuple[int, int] | None = None,
        rows_from: str = "",
    ) -> SensorGeometry:
        """The one way geometries are built from beam angles (metadata, model table, fits).

        Args:
            altitude_deg: (H,) beam elevations, degrees, row 0 = top.
            azimuth_deg: (H,) beam azimuth offsets, degrees; None = zeros.
            columns: W.
            shift: (H,) destagger shift; None = the one that lines up beams pointing the same
                way (:func:`lidarenh.sensor.ouster_json.shifts_from_azimuth`).
            beam_to_lidar, lidar_to_sensor: (4, 4) metres; None = identity.
        """
        altitude = np.asarray(altitude_deg, dtype=np.float64).reshape(-1)
        azimuth = np.zeros(len(altitude)) if azimuth_deg is None else azimuth_deg
        return cls(
            beam_altitude_deg=altitude,
            beam_azimuth_deg=azimuth,
            columns=columns,
            pixel_shift_by_row=shifts_from_azimuth(azimuth, columns) if shift is None else shift,
            beam_to_lidar=np.eye(4) if beam_to_lidar is None else beam_to_lidar,
            lidar_to_sensor=np.eye(4) if lidar_to_sensor is None else lidar_to_sensor,
            frequency_hz=frequency_hz,
            model=model,
            column_window=column_window,
            source=source,
            rows_from=rows_from,
        )

    @classmethod
    def from_metadata(cls, source: object) -> SensorGeometry:
        """Geometry from an Ouster metadata JSON (path, JSON text or parsed dict).

        Reads both the legacy flat format (firmware 2.x) and the current nested one
        (``sensor_info`` / ``beam_intrinsics`` / ``lidar_data_format``) without ouster-sdk.
        """
        return cls.from_beams(**metadata_fields(source))

    @classmethod
    def from_model(
        cls, name: str, columns: int = 1024, frequency_hz: float = 10.0
    ) -> SensorGeometry:
        """Nominal geometry of a built-in model, e.g. ``"os0-128"``, ``"OS-1-64"``, ``"os2-32"``."""
        return cls.from_beams(**nominal_fields(name, columns=columns, frequency_hz=frequency_hz))

    def to_dict(self) -> dict:
        """Plain-JSON description (for manifests and model cards)."""
        return {
            "model": self.model,
            "beams": self.H,
            "columns": self.W,
            "frequency_hz": self.frequency_hz,
            "beam_altitude_deg": self.beam_altitude_deg.tolist(),
            "beam_azimuth_deg": self.beam_azimuth_deg.tolist(),
            "pixel_shift_by_row": self.pixel_shift_by_row.tolist(),
            "beam_to_lidar": self.beam_to_lidar.tolist(),
            "lidar_to_sensor": self.lidar_to_sensor.tolist(),
            "column_window": list(self.column_window),
            "source": self.source,
            "rows_from": self.rows_from,
        }

    @classmethod
    def from_dict(cls, d: dict) -> SensorGeometry:
        """Inverse of :meth:`to_dict`."""
        return cls(
            beam_altitude_deg=d["beam_altitude_deg"],
            beam_azimuth_deg=d["beam_azimuth_deg"],
            columns=d["columns"],
            pixel_shift_by_row=d["pixel_shift_by_row"],
            beam_to_lidar=d["beam_to_lidar"],
            lidar_to_sensor=d["lidar_to_sensor"],
            frequency_hz=d.get("frequency_hz", 10.0),
            model=d.get("model", ""),
            column_window=tuple(d["column_window"]) if d.get("column_window") else None,
            source=d.get("source", ""),
            rows_from=d.get("rows_from", ""),
        )

