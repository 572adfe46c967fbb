"""The elevation rings of a recording: how many, and at which elevations, from its scans.

A scan taken while the sensor turns (hand-held, deskewed afterwards) has tilted rings: its
plain elevation histogram shows a ring twice (the two sides of the tilt) or smeared, and
the peaks that recur over such scans are not the sensor's rings (BALM's moving scans 35-69
give 83 "rings" for 64). So the rings are fitted in rounds: peaks that recur over the scans
(:func:`lidarenh.sensor.beams.persistent_rings`), each scan levelled by its tilt under
those rings (:func:`lidarenh.sensor.tilt.scan_tilt_deg`), peaks again from the levelled
elevations, until the rings stop changing. A levelled scan shows each ring once.

Steps 2a-c of the projection's recipe (:func:`lidarenh.sensor.projection.fit_geometry`):
the count (:func:`ring_count`), unless given, estimated on disjoint runs of the scans and
accepted only when they agree, else one warning names ``--beams`` and the most stable
estimate (the one whose count held over most rounds) is used; the elevations
(:func:`ring_elevations`); a check that they are rings (:func:`check_rings`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.errors import LidarEnhError, warn
from lidarenh.sensor.beams import fit_beam_altitudes, persistent_rings
from lidarenh.sensor.elevation import nearest_ring, point_angles
from lidarenh.sensor.rings import MAX_RINGS
from lidarenh.sensor.tilt import scan_tilt_deg

ROUNDS = 8  # levelling rounds at most (BALM's moving scans settle in 2-5)
SETTLED_DEG = 0.01  # rings that move less than this between rounds have settled
# Points within a quarter gap of their ring: ~0.5 for random elevations, >= 0.75 on every
# real recording here (BALM's hand-held scans the lowest); below this there are no rings.
MIN_RING_SHARPNESS = 0.65
SUBSETS = 2  # disjoint runs of the fit scans whose counts must agree
MIN_SUBSET_SCANS = 4  # fewer fit scans a run: one estimate, nothing to compare


@dataclass
class RingEstimate:
    """Rings fitted on some scans: (K,) altitudes (deg, descending), the count after each
    round, and the scans (their places among the fit scans) it came from."""

    altitude_deg: np.ndarray
    counts: list[int]
    scans: range

    @property
    def held(self) -> int:
        """Rounds at the end over which the count did not change (its stability)."""
        last = self.counts[-1]
        return next((i for i, c in enumerate(reversed(self.counts)) if c != last),
                    len(self.counts))


def levelled_rings(elevations: list[np.ndarray], ranges: list[np.ndarray],
                   points: list[np.ndarray], beams: int | None = None,
                   scans: range | None = None, start: np.ndarray | None = None) -> RingEstimate:
    """Rings that recur over levelled scans (see the module docstring).

    Args:
        elevations, ranges: per scan, (N,) elevation (deg) and range (m) of its valid points.
        points: per scan, (N, 3) float64 those points, metres.
        beams: the ring count, when known.
        start: rings to level the scans by in the first round (other scans' estimate);
            None = the peaks of the plain elevations.
    """
    if start is None:
        altitude = persistent_rings(elevations, ranges, beams=beams)
    else:
        altitude = np.asarray(start, dtype=np.float64)
    counts = [len(altitude)]
    for _ in range(ROUNDS):
        if len(altitude) < 3:  # no ring pattern to level by
            break
        levelled = [e - _tilt_about_median(altitude, p)
                    for e, p in zip(elevations, points, strict=True)]
        new = persistent_rings(levelled, ranges, beams=beams)
        settled = len(new) == len(altitude) and np.abs(new - altitude).max() < SETTLED_DEG
        altitude = new
        counts.append(len(altitude))
        if settled:
            break
    return RingEstimate(altitude, counts, scans or range(len(points)))


def _tilt_about_median(altitude: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N,) a scan's tilt (:func:`scan_tilt_deg`) less its median: the tilt's constant part
    is free (any offset of the rings is taken up by it), so without this the rings would
    wander from round to round; anchored, they keep the scans' median elevation."""
    tilt = scan_tilt_deg(altitude, points, np.ones(len(points), bool))
    return tilt - np.median(tilt) if tilt.size else tilt


def ring_count(elevations: list[np.ndarray], ranges: list[np.ndarray],
               points: list[np.ndarray], where: str) -> int | None:
    """The ring count of a recording from its fit scans (in order), or None when they are
    too few for `SUBSETS` runs of `MIN_SUBSET_SCANS` (:func:`ring_elevations` then finds it).

    The count is estimated on `SUBSETS` disjoint runs of the scans; when they agree
    (:func:`agreed_count`), that count; when not, a warning (naming ``--beams``) and the
    count of the most stable run.
    """
    if len(points) < SUBSETS * MIN_SUBSET_SCANS:
        return None
    bounds = np.linspace(0, len(points), SUBSETS + 1).round().astype(int)
    runs = [range(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    estimates = [levelled_rings([elevations[i] for i in run], [ranges[i] for i in run],
                                [points[i] for i in run], scans=run) for run in runs]
    count = agreed_count(estimates, elevations, ranges, points)
    if count is None:
        stable = max(estimates, key=lambda e: (e.held, len(e.scans)))
        count = len(stable.altitude_deg)
        seen = ", ".join(f"{len(e.altitude_deg)} on fit scans {e.scans.start + 1}-"
                         f"{e.scans.stop}" for e in estimates)
        warn(f"{where}: the ring count is not stable over the recording ({seen} of "
             f"{len(points)}); using {count}, the most stable; name it with --beams N "
             f"(or sensor: {{beams: N}})")
    return count


def ring_elevations(elevations: list[np.ndarray], ranges: list[np.ndarray],
                    points: list[np.ndarray], beams: int | None) -> np.ndarray:
    """(K,) ring altitudes (deg, descending) of a recording from its fit scans: `beams`
    rings (None: as many as recur) that recur over the scans once each is levelled
    (:func:`levelled_rings`); of a single scan with `beams` given, its plain elevation comb
    (:func:`lidarenh.sensor.beams.fit_beam_altitudes`).

    Args:
        elevations, ranges: per scan, (N,) elevation (deg) and range (m) of its valid points.
        points: per scan, (N, 3) float64 those points, metres.
    """
    if beams is not None and len(points) == 1:
        return fit_beam_altitudes(elevations[0], beams, ranges_m=ranges[0])
    if beams is not None and beams < 1:
        return np.empty(0)
    return levelled_rings(elevations, ranges, points, beams).altitude_deg


def check_rings(altitude: np.ndarray, scans: list[np.ndarray], valids: list[np.ndarray],
                asked: bool, where: str) -> None:
    """Raise unless the fitted `altitude` are rings of the scans: 1 to ``MAX_RINGS`` of them
    and, unless the count was `asked` (the user's call), points near them: a median
    :func:`ring_sharpness` over the scans of at least `MIN_RING_SHARPNESS`.

    Args:
        scans: (N, 3) float64 points of each fit scan; valids: (N,) bool their returns.
    """
    if not 1 <= len(altitude) <= MAX_RINGS:
        raise LidarEnhError(
            f"{where}: expected rings (a ring field, a firing order or a comb of elevations), "
            f"found {len(altitude)} elevation peaks that recur over the scans"
        )
    if asked:
        return
    sharpness = float(np.median([ring_sharpness(altitude, p, v)
                                 for p, v in zip(scans, valids, strict=True)]))
    if sharpness < MIN_RING_SHARPNESS:
        raise LidarEnhError(
            f"{where}: expected rings (a ring field, a firing order or a comb of elevations), "
            f"found points scattered between {len(altitude)} elevation peaks "
            f"({100 * sharpness:.0f} % within a quarter gap of one, random points give 50 %)"
        )


def ring_sharpness(altitude_deg: np.ndarray, xyz: np.ndarray, valid: np.ndarray) -> float:
    """Share of a scan's valid points within a quarter ring gap of their nearest ring, once
    levelled (:func:`lidarenh.sensor.tilt.scan_tilt_deg`): ~1 for rings, 0.5 for random."""
    elevation, _ = point_angles(xyz)
    if not valid.any():
        return 0.0
    levelled = elevation[valid] - scan_tilt_deg(altitude_deg, xyz, valid)[valid]
    offset = np.abs(levelled - altitude_deg[nearest_ring(altitude_deg, levelled)])
    # one ring (a 2D scanner): "a quarter gap" is taken as half a degree
    gap = float(np.median(np.abs(np.diff(altitude_deg)))) if len(altitude_deg) > 1 else 2.0
    return float(np.mean(offset < 0.25 * gap))


def agreed_count(estimates: list[RingEstimate], elevations, ranges, points) -> int | None:
    """The ring count the runs of scans agree on, or None.

    They agree when their estimates have one count and one pattern (:func:`_same_pattern`);
    or, counts differing, when one estimate's count comes back
    from each other run's scans levelled by its rings (those scans, levelled better, find
    the same rings: BALM's moving scans settle on 83 -> 71 rings alone, and on 64 when
    levelled by the still scans' rings); if several counts come back so, none is agreed.
    """
    counts = {len(e.altitude_deg) for e in estimates}
    if len(counts) == 1:
        first = estimates[0].altitude_deg
        same = all(_same_pattern(first, e.altitude_deg) for e in estimates[1:])
        return counts.pop() if same else None
    confirmed = set()
    for e in estimates:
        others = [o for o in estimates if o is not e]
        if all(_blind_to_the_rest(e.altitude_deg, o.altitude_deg,
                                  [elevations[i] for i in o.scans])
               or len(levelled_rings([elevations[i] for i in o.scans],
                                     [ranges[i] for i in o.scans],
                                     [points[i] for i in o.scans],
                                     start=e.altitude_deg).altitude_deg) == len(e.altitude_deg)
               for o in others):
            confirmed.add(len(e.altitude_deg))
    return confirmed.pop() if len(confirmed) == 1 else None


def _same_pattern(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two ring sets of one count agree: each ring within a quarter gap of the other's
    once ``A + D sin e`` is fitted out of their difference: each scan's tilt takes up that
    much of the rings (:mod:`lidarenh.sensor.ring_search`), so rings fitted on scans that
    moved differently may differ by it (BALM's moving runs: up to 0.8 deg at -45 deg)."""
    if len(a) < 3:
        return True
    design = np.stack([np.ones(len(a)), np.sin(np.radians(a))], axis=1)
    coef = np.linalg.lstsq(design, a - b, rcond=None)[0]
    residual = a - b - design @ coef
    return bool(np.abs(residual).max() < 0.25 * float(np.median(np.abs(np.diff(a)))))


BLIND_SHARE = 0.05  # a ring with this share of a run's mean points a ring is not seen there


def _blind_to_the_rest(rings: np.ndarray, fewer: np.ndarray, elevations) -> bool:
    """Whether an estimate with `fewer` rings agrees with `rings` where its scans see: each
    of its rings within a quarter gap of one of `rings`, and the rest of `rings` holding
    (almost) none of its scans' points (Hilti's still scans: the lowest 4 of 32 rings see
    nothing)."""
    if len(fewer) >= len(rings) or len(rings) < 2:
        return False
    quarter = 0.25 * float(np.median(np.abs(np.diff(rings))))
    near = np.abs(fewer[:, None] - rings[None, :])  # (fewer, rings)
    if np.any(near.min(axis=1) >= quarter):
        return False
    e = np.concatenate(elevations)
    held = np.array([np.sum(np.abs(e - r) < quarter) for r in rings], dtype=np.float64)
    rest = near.min(axis=0) >= quarter
    return bool(np.all(held[rest] < BLIND_SHARE * held[~rest].mean()))
