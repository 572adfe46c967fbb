"""How well an unorganized cloud became a lidar image: points kept and ring steps off.

Two figures of one frame say whether its rows are rings (the issue of ring recovery on scans
it was never tuned on: 75 rows for 64 rings, 89 % kept, silently):

* kept: the returns on a pixel (either layer: the second-return layer holds the nearest of a
  pixel's other points), percent of all returns, or of the distinct ones when that is under
  `MIN_KEPT` (exact copies of a point can never have pixels of their own);
* ring steps off: percent of vertically adjacent pixel pairs (both points farther than
  `FAR_M`) whose elevations differ by under half or over 1.5 times the gap between their
  rows' rings: a row that holds the next ring over part of the turn steps 0 or 2 gaps there.

A scan is broken when kept < `MIN_KEPT` or, for rows from elevation rings, steps off >
`MAX_STEPS_OFF` (rows from a ring field or the firing order are the lasers by construction:
there the steps show the lasers' own offsets, e.g. an HDL-64E's ~2 % between near points of
its two blocks); the cloud-folder reader warns (one line, with the cause) at the first
broken scan of a recording.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from lidarenh.errors import warn
from lidarenh.io.clouds.to_frame import RING_FIELDS, find_field
from lidarenh.sensor.compensated import moved_no_returns
from lidarenh.sensor.rings import ELEVATION

FAR_M = 5.0
MIN_KEPT = 95.0  # percent of the distinct returns
MAX_STEPS_OFF = 1.0  # percent of the far vertical pairs


@dataclass
class ScanFigures:
    """rows, kept (% of the returns), ring steps off (%, NaN without pairs), and whether the
    rows are elevation rings (whose steps off say a row holds the wrong ring)."""

    rows: int
    kept: float
    steps_off: float
    elevation_rows: bool = True

    def problem(self) -> str | None:
        """Why the scan's image is broken, or None."""
        causes = []
        if self.kept < MIN_KEPT:
            causes.append(f"keeps {self.kept:.1f} % of its distinct points (< {MIN_KEPT:g} %: "
                          "points lost to pixel collisions)")
        if self.elevation_rows and self.steps_off > MAX_STEPS_OFF:
            causes.append(f"has {self.steps_off:.1f} % of its ring steps off (> "
                          f"{MAX_STEPS_OFF:g} %: rows that hold the next ring)")
        return " and ".join(causes) or None


def cloud_returns(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) float64 xyz of a structured cloud and (N,) bool its returns: finite, not at the
    origin and, in a cloud with a ring field, not a no-return that a motion compensation moved
    off the origin (:func:`lidarenh.sensor.compensated.moved_no_returns`, as the projection)."""
    xyz = np.stack([np.asarray(points[n], dtype=np.float64).reshape(-1) for n in "xyz"], -1)
    returns = np.isfinite(xyz).all(axis=1) & (np.abs(xyz).sum(axis=1) > 0)
    ring = find_field(points.dtype.names or (), RING_FIELDS)
    if ring is not None:
        returns &= ~moved_no_returns(xyz, np.asarray(points[ring]).reshape(-1), returns)
    return xyz, returns


def returns_of(points: np.ndarray) -> np.ndarray:
    """(N, 3) float64 the returns (:func:`cloud_returns`) of a structured cloud."""
    xyz, returns = cloud_returns(points)
    return xyz[returns]


def return_count(points: np.ndarray) -> int:
    """How many points of a structured cloud are returns (:func:`cloud_returns`)."""
    return int(np.count_nonzero(cloud_returns(points)[1]))


def kept_percent(frame, distinct: bool = True) -> float:
    """Percent of the frame's returns on a pixel, either layer of its image (of the distinct
    ones: distinct points on a pixel over distinct returns; else of all)."""
    if not distinct:
        return 100.0 * float(frame.on_pixels().size) / max(1, return_count(frame.points))
    xyz = returns_of(frame.points)
    on = np.stack([np.asarray(frame.points[n], dtype=np.float64).reshape(-1)[frame.on_pixels()]
                   for n in "xyz"], -1)
    return 100.0 * len(np.unique(on, axis=0)) / max(1, len(np.unique(xyz, axis=0)))


def ring_steps_off(frame) -> float:
    """Percent of vertically adjacent far pixel pairs whose elevation step is under 0.5 or
    over 1.5 times their rows' ring gap (see the module docstring); NaN without pairs."""
    far = (frame.point_index >= 0) & (frame.range > FAR_M)
    pairs = far[:-1] & far[1:]
    if not pairs.any():
        return float("nan")
    p = frame.xyz  # float32: a step is 0.5 ring gaps (~0.2 deg or more) from either bound
    elevation = np.degrees(np.arctan2(p[..., 2], np.hypot(p[..., 0], p[..., 1])))
    gap = -np.diff(np.asarray(frame.geometry.beam_altitude_deg, dtype=np.float32))[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        step = (elevation[:-1] - elevation[1:]) / gap
    off = (step < 0.5) | (step > 1.5)
    return float(100.0 * np.count_nonzero(off & pairs) / np.count_nonzero(pairs))


def scan_figures(frame) -> ScanFigures:
    """:class:`ScanFigures` of one frame; the distinct points are counted only when the
    plain share is under `MIN_KEPT` (np.unique costs more than the rest)."""
    kept = kept_percent(frame, distinct=False)
    if kept < MIN_KEPT:
        kept = kept_percent(frame)
    return ScanFigures(frame.point_index.shape[0], kept, ring_steps_off(frame),
                       frame.geometry.rows_from == ELEVATION)


class ScanWatch:
    """The figures of every scan a recording has made into an image, and one warning at its
    first broken scan (with the cause); :meth:`summary` for ``lidarenh info``."""

    def __init__(self, where: str):
        self.where = where
        self.figures: dict[int, ScanFigures] = {}
        self.warned = False

    def check(self, index: int, frame, name: str = "") -> ScanFigures:
        """Figures of scan `index` (its `frame`); warns once per recording when broken."""
        figures = self.figures.get(index)
        if figures is None:
            figures = self.figures[index] = scan_figures(frame)
        problem = figures.problem()
        if problem and not self.warned:
            self.warned = True
            warn(f"{self.where}: scan {index}{f' ({name})' if name else ''} {problem}; its "
                 f"image has {figures.rows} rows (name the sensor with --beams N or sensor: "
                 f"{{beams: N}} if that is not its ring count)")
        return figures

    def summary(self) -> str:
        """rows, kept and steps off over the scans checked, and how many are broken."""
        if not self.figures:
            return "no scan checked"
        kept = np.array([f.kept for f in self.figures.values()])
        steps = np.array([f.steps_off for f in self.figures.values()])
        broken = sum(f.problem() is not None for f in self.figures.values())
        return (f"{next(iter(self.figures.values())).rows} rows; kept {kept.min():.1f}-"
                f"{kept.max():.1f} % of the points; ring steps off at most "
                f"{np.nanmax(steps) if np.isfinite(steps).any() else float('nan'):.2f} %; "
                f"{broken} of {len(self.figures)} scans checked broken (kept < {MIN_KEPT:g} % "
                f"or, on elevation rows, steps off > {MAX_STEPS_OFF:g} %)")


@runtime_checkable
class ScanChecked(Protocol):
    """A recording that checks the scans it projects (the cloud-folder reader)."""

    watch: ScanWatch


def ring_check_note(recording: object, label: str) -> str | None:
    """``"<label>: unorganized clouds, <rows, kept, steps off>"`` for a recording whose scans
    were projected from unorganized clouds, else None."""
    if not isinstance(recording, ScanChecked) or not recording.watch.figures:
        return None
    return f"{label}: unorganized clouds, {recording.watch.summary()}"
