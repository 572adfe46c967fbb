"""How well unorganized clouds become lidar images: per scan rows, points kept and ring purity.

For every scan of each recording (a folder of clouds, or anything `lidarenh info` opens):

* rows and how they were found (ring field, firing order, elevation rings);
* points kept: returns on a pixel, either layer of the image (the first, or the second-return
  layer that holds the nearest of a pixel's other points; the rest lost a collision), percent
  of all returns, and distinct points on a pixel over the distinct returns (exact copies of a
  point counted once: a nuScenes sweep holds ~10 %); with a ring field, no-returns a motion
  compensation moved off the origin are not returns (lidarenh.sensor.compensated);
* ring order: the median elevations of the rows, from points farther than 5 m, must fall in
  strict order with no gap under half the median gap (one ring per row); printed as the
  smallest gap over the median gap, from the plain elevations and, for elevation rings, from
  the elevations with the scan's tilt removed (the rings in the sensor's own frame: a scan
  taken while a hand-held sensor turns has tilted rings, see
  :func:`lidarenh.sensor.tilt.scan_tilt_deg`);
* ring spread per row: the interquartile range of each row's elevations (far points), deg,
  median and largest over the rows (a row holding two rings spreads over a ring gap);
* ring steps off: the share of vertically adjacent pixels (both points farther than 5 m)
  whose elevations differ by less than half or more than 1.5 times the gap between their rows'
  rings. A tilt moves both points of a pair alike (it varies slowly with azimuth), so this
  checks one ring per row without any tilt model: a row that holds the next ring over part of
  the turn shows there as a step of 0 or 2 gaps;
* row fill: share of a row's columns with a point, median and smallest over the rows.

A scan that keeps under 95 % of its points, or (rows from elevation rings) has over 1 % of
its ring steps off, is flagged on its line and in one warning line per recording.

    python eval/projection_quality.py RECORDING... [--scans N] [--columns W] [--beams N]
        [--sensor MODEL] [--fit-on A-B --held C-D]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from lidarenh.errors import exit_status
from lidarenh.io.clouds.quality import (
    FAR_M,
    MAX_STEPS_OFF,
    MIN_KEPT,
    cloud_returns,
    kept_percent,
    ring_steps_off,
)
from lidarenh.io.sources import open_recording
from lidarenh.sensor.rings import ELEVATION
from lidarenh.sensor.tilt import scan_tilt_deg

MIN_ROW_POINTS = 20  # a row median from fewer far points is noise, not a ring


def scan_quality(frame) -> dict:
    """Figures of one LidarFrame made from an unorganized cloud."""
    xyz, valid = cloud_returns(frame.points)
    hit = frame.point_index >= 0
    kept = 100.0 * frame.on_pixels().size / max(1, valid.sum())
    # exact copies of a point (nuScenes sweeps hold ~10 %) can never have pixels of their own
    kept_distinct = kept_percent(frame)
    far = hit & (frame.range > FAR_M)
    rows = np.nonzero(far)[0]
    p = frame.xyz[far].astype(np.float64)
    elevation = np.degrees(np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1])))
    tilt = np.zeros(len(xyz))
    if frame.geometry.rows_from == ELEVATION:
        tilt = scan_tilt_deg(frame.geometry.beam_altitude_deg, xyz, valid)
    raw = row_order(rows, elevation, frame.point_index.shape[0])
    level = row_order(rows, elevation - tilt[frame.point_index[far]], frame.point_index.shape[0])
    fill = hit.mean(axis=1)
    steps_off = ring_steps_off(frame)
    return {
        "rows": frame.point_index.shape[0],
        "kept": kept,
        "kept_distinct": kept_distinct,
        "ordered": raw[0],
        "gap_ratio": raw[1],
        "level_ordered": level[0],
        "level_gap_ratio": level[1],
        "spread_median": float(np.median(level[2])) if level[2] else float("nan"),
        "spread_max": float(np.max(level[2])) if level[2] else float("nan"),
        "fill_median": float(np.median(fill)),
        "fill_min": float(fill.min()),
        "steps_off": steps_off,
    }


def row_order(rows: np.ndarray, elevation: np.ndarray, count: int):
    """(strictly ordered?, smallest gap / median gap, per-row IQR list) of row medians."""
    median, spread = [], []
    for r in range(count):
        e = elevation[rows == r]
        if e.size >= MIN_ROW_POINTS:
            median.append(np.median(e))
            spread.append(float(np.subtract(*np.percentile(e, [75, 25]))))
    gaps = -np.diff(np.array(median))
    ordered = bool(len(gaps) and np.all(gaps > 0))
    ratio = float(gaps.min() / np.median(gaps)) if len(gaps) else 0.0
    return ordered, ratio, spread


def report(path: str, scans: int | None, columns: int | None, beams: int | None = None,
           sensor: str | None = None, fit_on: str | None = None,
           held: str | None = None) -> list[dict]:
    """Print one line per scan of the recording at `path`; returns the figures."""
    options = {k: v for k, v in (("columns", columns), ("beams", beams), ("sensor", sensor),
                                 ("fit_on", fit_on), ("scans", held)) if v is not None}
    rec = open_recording(path, **options)
    geo = rec.geometry
    picks = range(len(rec)) if scans is None else np.unique(
        np.linspace(0, len(rec) - 1, min(scans, len(rec))).round().astype(int))
    print(f"{path}: {geo.H} x {geo.W}, rows from {geo.rows_from or 'nearest beam'}, "
          f"{geo.frequency_hz:g} Hz" + (f"; ring model fitted on scans {fit_on}" if fit_on
                                       else "") + (f"; scans {held} (numbered from 0 below)"
                                                   if held else ""))
    print(" scan  rows  kept%  distinct%  ordered  min/median gap  levelled: ordered  gap  "
          "spread med/max deg  fill med/min  steps off %")
    figures = []
    for i in picks:
        q = scan_quality(rec[int(i)])
        figures.append(q)
        print(f"{int(i):5d} {q['rows']:5d} {q['kept']:6.2f} {q['kept_distinct']:9.2f}  "
              f"{_yes(q['ordered']):7s}"
              f"  {q['gap_ratio']:14.2f}  {_yes(q['level_ordered']):>16s}"
              f" {q['level_gap_ratio']:5.2f}  {q['spread_median']:8.2f} / {q['spread_max']:5.2f}"
              f"     {q['fill_median']:.2f} / {q['fill_min']:.2f}  {q['steps_off']:11.3f}"
              f"{'  BROKEN' if _broken(q, geo) else ''}")
    kept = np.array([q["kept"] for q in figures])
    distinct = np.array([q["kept_distinct"] for q in figures])
    steps = np.array([q["steps_off"] for q in figures])
    print(f"summary: rows {geo.H} ({geo.rows_from}), kept median {np.median(kept):.2f} %, "
          f"min {kept.min():.2f} % (of distinct points: median {np.median(distinct):.2f} %, "
          f"min {distinct.min():.2f} %); plain elevations: rows in order on "
          f"{sum(q['ordered'] for q in figures)} of {len(figures)} scans, one ring a row "
          f"(no gap under half the median) on {_one_ring_each(figures, '')}, smallest gap "
          f"ratio {min(q['gap_ratio'] for q in figures):.2f}; levelled: in order on "
          f"{sum(q['level_ordered'] for q in figures)}, one ring a row on "
          f"{_one_ring_each(figures, 'level_')}, smallest gap ratio "
          f"{min(q['level_gap_ratio'] for q in figures):.2f}; ring steps off (no tilt model): "
          f"median {np.nanmedian(steps):.3f} %, largest {np.nanmax(steps):.2f} %, over 1 % on "
          f"{int(np.sum(steps > 1.0))} scans")
    broken = [int(i) for i, q in zip(picks, figures, strict=True) if _broken(q, geo)]
    if broken:
        shown = ", ".join(map(str, broken[:8])) + (", ..." if len(broken) > 8 else "")
        print(f"warning: {path}: {len(broken)} of {len(figures)} scans broken (kept < "
              f"{MIN_KEPT:g} % or, rows from {ELEVATION}, ring steps off > {MAX_STEPS_OFF:g} "
              f"%): scans {shown}; name the sensor with --beams N if {geo.H} rows is not its "
              f"ring count", file=sys.stderr)
    return figures


def _broken(q: dict, geo) -> bool:
    """Whether a scan's figures say its image is broken (as lidarenh.io.clouds.quality)."""
    kept = q["kept"] if q["kept"] >= MIN_KEPT else q["kept_distinct"]
    steps = q["steps_off"] if geo.rows_from == ELEVATION else 0.0
    return kept < MIN_KEPT or steps > MAX_STEPS_OFF


def _one_ring_each(figures: list[dict], kind: str) -> int:
    """Scans whose row medians are in strict order with no gap under half the median gap."""
    return sum(q[f"{kind}ordered"] and q[f"{kind}gap_ratio"] >= 0.5 for q in figures)


def _yes(flag: bool) -> str:
    return "yes" if flag else "NO"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recordings", nargs="+")
    parser.add_argument("--scans", type=int, default=None, help="scans spread over each "
                        "recording (default: every scan)")
    parser.add_argument("--columns", type=int, default=None, help="image width override")
    parser.add_argument("--beams", type=int, default=None,
                        help="the sensor's ring count (default: estimated)")
    parser.add_argument("--sensor", default=None,
                        help="the sensor model (OS0-64, HDL-64E, ...), which says the rings")
    parser.add_argument("--fit-on", default=None, help="cloud folders: the scans the ring "
                        "model is fitted on, e.g. 0-34 (default: all)")
    parser.add_argument("--held", default=None, help="cloud folders: the scans judged, e.g. "
                        "35-69 (default: all); with --fit-on, held out by construction")
    args = parser.parse_args(argv)
    return exit_status("projection_quality", _report_all, args)


def _report_all(args: argparse.Namespace) -> None:
    for path in args.recordings:
        report(path, args.scans, args.columns, args.beams, args.sensor, args.fit_on, args.held)


if __name__ == "__main__":
    raise SystemExit(main())
