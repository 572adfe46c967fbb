"""The motion of a scan in its elevation rings: a search over the ring pattern, then a fit.

A scan taken while the sensor moves, and deskewed afterwards (the hand-held BALM keyframes),
has rings that are neither cones about the cloud's origin nor tilted alike in every
direction. Towards each azimuth a ring's elevation is off by

    d = A + (B cos e + C sin e) / range + D sin e   (deg; e the elevation, range in m)

A is the turn's tilt; B and C are the vertical and horizontal shifts of the origin; D is
what the rotation adds that grows with the elevation. A..D vary along the azimuth, which is
the time of the sweep, and they jump at its seam (azimuth +-180 deg, where an Ouster sweep
starts and ends).

A least-squares fit from each point's nearest ring fails where d is half a ring gap or more:
the nearest ring is then the next one, and the fit keeps it. So the fit goes in three steps:

1. Search. Each of the sectors is searched for the offset A and the shift C under which the
   most points lie on a ring. The recording's ring pattern, with its uneven gaps, tells one
   ring from the next.
2. Choose. The offsets of all sectors are chosen together along the azimuth, smooth from
   one sector to the next (a Viterbi path).
3. Fit. A..D are fitted by least squares on the points within a gate of their ring. The
   parameters run linearly in azimuth between sector centres; they are tied by a weak
   smoothness term, and not across the seam.

A turn during the sweep carries points of its start across the seam, among points of its
end: the two sectors beside the seam can hold both ends. So their search is not used (their
neighbours start them), and in the fit a point there that its own end's parameters leave off
its ring may be fitted by the other end's. Rows are then given by the tables of the point's
own azimuth alone, so the points carried across can take a wrong ring: on the simulated
sweeps of tests/sensor/test_ring_search.py, 0.14 % of all points at a 20 deg/s turn and
0.6 % at 60 deg/s, all of them carried across.

:mod:`lidarenh.sensor.tilt` calls this with its sectors' first guess, and applies the result
as tables over the azimuth.
"""

from __future__ import annotations

import numba
import numpy as np

_JIT = dict(cache=True, nogil=True, error_model="numpy")

SEARCH_HALF_DEG = 2.5  # offsets searched on either side of the first guess
SEARCH_STEP_DEG = 0.1
SHIFTS = np.arange(-10.0, 10.5, 2.0)  # the horizontal shifts C searched, deg m
SEARCH_EVERY = 2  # the search and the fit look at every 2nd fit point
ON_RING_DEG = 0.2  # in the search, a point this near a ring is on it
SMOOTH = 0.15  # Viterbi cost of an offset step between sectors: per point, per deg^2
GATES_DEG = (0.3, 0.15)  # the least-squares rounds' gates around the rings
RIDGE = 1.0  # weight of the second differences of the parameters along the sectors
MIN_SECTOR_POINTS = 30  # fewer in a sector: not searched (its neighbours decide it)
FEATURES = 4  # A, B, C, D
STILL_GATE_DEG, STILL_SHARE = 0.15, 0.95  # a first guess this good is kept (see fit)
SEAM_GATE_DEG = 0.15  # next to the seam, a point this near its ring keeps its own end


def fit(elevation, azimuth, ranges, altitude, guess, gradient, low, per_deg, table):
    """(sectors, 4) float64 A, B, C, D at the sector centres (see the module docstring).

    Args:
        elevation, azimuth, ranges: (M,) float the fit points (deg, rad, m).
        altitude: (H,) float64 ring elevations (deg), descending.
        guess, gradient: (sectors,) float64 first guess of A and B at each sector centre (a
            fit modulo about one ring gap). Where it already puts `STILL_SHARE` of the points
            within `STILL_GATE_DEG` of their rings (a scan from a still origin), it is the
            answer, with C = D = 0.
        low, per_deg, table: the nearest-ring lookup (:func:`lidarenh.sensor.elevation.ring_table`).
    """
    e = np.asarray(elevation, dtype=np.float64)
    features = _features(e, np.asarray(ranges, dtype=np.float64))
    sectors = guess.size
    place = (np.asarray(azimuth, dtype=np.float64) + np.pi) * (sectors / (2 * np.pi))
    first, second, weight = _hats(place - 0.5, sectors)
    sector = np.minimum(place.astype(np.int64), sectors - 1)
    other = _seam(sector, sectors)
    start = np.zeros((sectors, FEATURES))
    start[:, 0], start[:, 1] = guess, gradient
    share = on_rings(e, features, first, second, weight, start, altitude, low, per_deg, table,
                     STILL_GATE_DEG)
    if share >= STILL_SHARE:
        return start
    count = 2 * int(round(SEARCH_HALF_DEG / SEARCH_STEP_DEG)) + 1
    every = slice(None, None, SEARCH_EVERY)
    # the end sectors may hold both ends of the sweep: not searched, their neighbours start
    # them (their scores stay 0)
    inner = np.arange(0, e.size, SEARCH_EVERY)
    inner = inner[(sector[inner] > 0) & (sector[inner] < sectors - 1)]
    score, shift = search(e[inner], features[inner, 2], sector[inner], guess, altitude, SHIFTS,
                          count, SEARCH_STEP_DEG, ON_RING_DEG, low, per_deg, table,
                          MIN_SECTOR_POINTS // SEARCH_EVERY)
    points = np.bincount(sector[every], minlength=sectors).astype(np.float64)
    path = viterbi(score, points, SEARCH_STEP_DEG, SMOOTH, guess)
    start = np.zeros((sectors, FEATURES))
    start[:, 0] = guess + (path - (count - 1) // 2) * SEARCH_STEP_DEG
    start[:, 2] = shift[np.arange(sectors), path]
    start[[0, -1], 2] = start[[1, -2], 2]
    return refine(e[every], features[every], first[every], second[every], weight[every],
                  other[every], start, altitude, low, per_deg, table, np.asarray(GATES_DEG),
                  RIDGE)


@numba.njit(**_JIT)
def _features(e, r):
    """(M, 4) float64 1, cos e / r, sin e / r and sin e of points at elevations `e` (deg) and
    ranges `r` (m; under 0.5 m taken as 0.5)."""
    out = np.empty((e.size, FEATURES))
    for i in range(e.size):
        rad = np.radians(e[i])
        cos, sin = np.cos(rad), np.sin(rad)
        inverse = 1.0 / max(r[i], 0.5)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = 1.0, cos * inverse, sin * inverse, sin
    return out


@numba.njit(**_JIT)
def _hats(place, sectors):
    """Sector centres each point lies between, and the second one's weight: `place` counts
    sector centres from the first; beyond the first or the last centre (next to the seam) a
    point takes that centre alone."""
    first, second = np.empty(place.size, np.int64), np.empty(place.size, np.int64)
    weight = np.empty(place.size)
    for i in range(place.size):
        k = int(np.floor(place[i]))
        if k < 0 or k >= sectors - 1:
            first[i] = second[i] = min(max(k, 0), sectors - 1)
            weight[i] = 0.0
        else:
            first[i], second[i], weight[i] = k, k + 1, place[i] - k
    return first, second, weight


def _seam(sector, sectors):
    """(M,) int64 the other end's centre of points in the first or last `sector` (-1 for the
    rest): a turn during the sweep carries the points its start moved across the seam into
    the last sector (and its end's into the first), among points of the other end."""
    return np.where(sector == 0, sectors - 1, np.where(sector == sectors - 1, 0, -1))


@numba.njit(**_JIT)
def tables(params, bins):
    """(4, bins) float32 A..D at the centres of `bins` equal azimuth bins from -pi, linear
    between the sector centres of `params` ((sectors, 4)) and flat beyond the end ones."""
    sectors, width = params.shape
    place = (np.arange(bins) + 0.5) * (sectors / bins) - 0.5
    first, second, weight = _hats(place, sectors)
    out = np.empty((width, bins), np.float32)
    for k in range(bins):
        for f in range(width):
            out[f, k] = (1.0 - weight[k]) * params[first[k], f] + weight[k] * params[second[k], f]
    return out


@numba.njit(**_JIT)
def search(e, s, sector, guess, altitude, shifts, count, step, tol, low, per_deg, table,
           min_points):
    """(sectors, count) points on a ring for each offset ``guess + (k - half) step`` and the
    best of the `shifts` C (with ``s = sin e / r``), and that C. Each point adds one to the
    offsets that put a ring within `tol` of it (a difference array per shift)."""
    sectors, half = guess.size, (count - 1) // 2
    reach = half * step + tol
    best, chosen = np.zeros((sectors, count)), np.zeros((sectors, count))
    order = np.argsort(sector)
    starts = np.searchsorted(sector[order], np.arange(sectors + 1))
    steps = np.zeros(count + 1)
    per_step, tol_steps = 1.0 / step, tol / step
    for q in range(sectors):
        members = order[starts[q]:starts[q + 1]]
        if members.size < min_points:
            continue
        for c in shifts:
            steps[:] = 0.0
            for i in members:
                u = e[i] - c * s[i] - guess[q]
                j = _nearest_ring(u, low, per_deg, table)
                while j > 0 and altitude[j - 1] - u < reach:
                    j -= 1  # the highest ring within reach
                while j < altitude.size and u - altitude[j] < reach:
                    centre = (u - altitude[j]) * per_step + half
                    _mark(steps, centre - tol_steps, centre + tol_steps, count)
                    j += 1
            on = 0.0
            for k in range(count):
                on += steps[k]
                if on > best[q, k]:
                    best[q, k], chosen[q, k] = on, c
    return best, chosen


@numba.njit(inline="always", **_JIT)
def _mark(steps, start, end, count):
    """Add one to the offsets k with start < k < end (a difference array of count + 1)."""
    first = max(int(np.floor(start)) + 1, 0)
    last = min(int(np.ceil(end)) - 1, count - 1)
    if first <= last:
        steps[first] += 1.0
        steps[last + 1] -= 1.0


@numba.njit(**_JIT)
def viterbi(score, points, step, smooth, guess):
    """(sectors,) int64 offset index per sector maximizing the points on rings less
    ``smooth * points * step_deg^2`` for each change of offset between neighbouring sectors
    (sectors in azimuth order, no wrap: the seam)."""
    sectors, count = score.shape
    back = np.zeros((sectors, count), np.int64)
    total = score[0].copy()
    for q in range(1, sectors):
        weight = smooth * max(0.5 * (points[q - 1] + points[q]), 1.0)
        new = np.empty(count)
        for k in range(count):
            here = guess[q] + k * step
            top, arg = -np.inf, 0
            for i in range(count):
                jump = here - guess[q - 1] - i * step
                value = total[i] - weight * jump * jump
                if value > top:
                    top, arg = value, i
            new[k], back[q, k] = top + score[q, k], arg
        total = new
    path = np.zeros(sectors, np.int64)
    path[-1] = np.argmax(total)
    for q in range(sectors - 1, 0, -1):
        path[q - 1] = back[q, path[q]]
    return path


@numba.njit(**_JIT)
def refine(e, features, first, second, weight, other, params, altitude, low, per_deg, table,
           gates, ridge):
    """(sectors, 4) float64 A..D by least squares, one round per gate (deg): the points within
    the gate of their nearest ring once levelled by the last round's parameters. A point with
    an `other` centre (>= 0: next to the seam, see :func:`_seam`) is levelled by that
    centre's parameters alone where its own leave it over `SEAM_GATE_DEG` off its ring and
    the other's put it nearer one."""
    sectors, width = params.shape
    smooth = _smoothness(sectors, width) * ridge
    for gate in gates:
        # the normal equations by 4 x 4 blocks: a point between centres q and q + 1 adds to
        # (q, q), (q, q + 1) and (q + 1, q + 1)
        near = np.zeros((sectors, width, width))
        cross, far = np.zeros_like(near), np.zeros_like(near)
        right = np.zeros((sectors, width))
        for i in range(e.size):
            q, r, w = first[i], second[i], weight[i]
            off, ring = _off_ring(e[i], features[i], params, q, r, w, altitude, low, per_deg,
                                  table)
            if other[i] >= 0:
                off2, ring2 = _off_ring(e[i], features[i], params, other[i], other[i], 0.0,
                                        altitude, low, per_deg, table)
                if abs(off) > SEAM_GATE_DEG and abs(off2) < abs(off):
                    q, r, w, off, ring = other[i], other[i], 0.0, off2, ring2
            if abs(off) >= gate:
                continue
            y = e[i] - altitude[ring]
            for a in range(width):
                fa = features[i, a]
                right[q, a] += (1.0 - w) * fa * y
                right[r, a] += w * fa * y
                for b in range(width):
                    ff = fa * features[i, b]
                    near[q, a, b] += (1.0 - w) * (1.0 - w) * ff
                    cross[q, a, b] += (1.0 - w) * w * ff
                    far[r, a, b] += w * w * ff
        normal = _assemble(near, cross, far, smooth)
        params = np.linalg.solve(normal, right.reshape(-1)).reshape(sectors, width)
    return params


@numba.njit(inline="always", **_JIT)
def _off_ring(e, f, params, q, r, w, altitude, low, per_deg, table):
    """(offset from its nearest ring (deg), that ring) of a point at elevation `e` with
    features `f` once levelled by the parameters between centres q and r (weight w on r)."""
    d = 0.0
    for k in range(f.size):
        d += f[k] * ((1.0 - w) * params[q, k] + w * params[r, k])
    level = e - d
    ring = _nearest_ring(level, low, per_deg, table)
    return level - altitude[ring], ring


@numba.njit(inline="always", **_JIT)
def _nearest_ring(level, low, per_deg, table):
    """The ring nearest elevation `level` (deg) by the lookup `table` (slot clamped)."""
    return table[int(min(max((level - low) * per_deg, 0.0), float(table.size - 1)))]


@numba.njit(**_JIT)
def _assemble(near, cross, far, smooth):
    """The normal matrix from the blocks of :func:`refine` and the smoothness term (plus 1e-6
    on the diagonal: a sector without points takes its neighbours')."""
    sectors, width = near.shape[0], near.shape[1]
    normal = smooth.copy()
    for q in range(sectors):
        r = min(q + 1, sectors - 1)
        for a in range(width):
            for b in range(width):
                normal[q * width + a, q * width + b] += near[q, a, b] + far[q, a, b]
                if r != q:
                    normal[q * width + a, r * width + b] += cross[q, a, b]
                    normal[r * width + b, q * width + a] += cross[q, a, b]
    for k in range(sectors * width):
        normal[k, k] += 1e-6
    return normal


@numba.njit(**_JIT)
def on_rings(e, features, first, second, weight, params, altitude, low, per_deg, table, gate):
    """Share of the points within `gate` (deg) of their nearest ring once levelled by the
    parameters `params` ((sectors, 4))."""
    on = 0
    for i in range(e.size):
        off = _off_ring(e[i], features[i], params, first[i], second[i], weight[i], altitude,
                        low, per_deg, table)[0]
        on += abs(off) < gate
    return on / max(e.size, 1)


@numba.njit(**_JIT)
def _smoothness(sectors, width):
    """(sectors * width,)^2 sum of squared second differences of each parameter along the
    sectors (no wrap)."""
    size = sectors * width
    out = np.zeros((size, size))
    for q in range(1, sectors - 1):
        for a in range(width):
            idx = ((q - 1) * width + a, q * width + a, (q + 1) * width + a)
            coef = (1.0, -2.0, 1.0)
            for m in range(3):
                for n in range(3):
                    out[idx[m], idx[n]] += coef[m] * coef[n]
    return out
