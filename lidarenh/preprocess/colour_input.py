"""What a colorizer network sees under its colour spec (``ColourSpec.net_input``).

Every input is made here, before the network (the network ranks nothing itself):

``"luminance"``: L itself, the image the sampler detects keypoints on.

``"luminance_rank"``: each return's rank of L within its image, on the 8-bit levels the
sampler's images have (:func:`luminance_ranks`): the same for any gain, gamma or exposure of
the sensor, so a sensor the network never saw gives the input it was trained on.

``"range_rank"``: each return's rank within the scan of the raw signal times
``max(range, near_field_m)^2``. The lab2 target's b is the per-scan rank of reflectivity, the
sensor's range-calibrated return; signal x range^2 is that calibration's inverse-square part,
and ``near_field_m`` stands for a return that stops growing as 1/range^2 closer than it (on
the real OS0 recordings here; ``eval/studies/colour_range_rule.py`` measures it). Ranks of the float
signal, not of the 8-bit L, whose ties and clipped top lose order. A scan whose L is the
fallback channel (reflectivity, already calibrated) is ranked as it is. Any gain or exposure
gives the same input, as with ``"luminance_rank"``.

The near field is a property of the sensor, and a simulator may have none: with
``ColourSpec.near_field == "estimated"`` each scan's own near field is
measured by :func:`estimate_near_field_m` (no target involved), so a scan whose signal follows
1/range^2 down to its nearest returns is corrected as such and a real OS0's is clamped where
its return stops growing.

Output: (H, W) float32, the lowest return at ``RANK_FLOOR``, the highest at 1, 0 where there is
no return.

:func:`rank_contrast` (a scan's ranks, ties averaged) is here too: the lab2 target's a and b
(:mod:`lidarenh.preprocess.colour`) and this input share it.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from lidarenh.errors import fail
from lidarenh.preprocess.colour_convert import current_record

RANK_FLOOR = 1.0 / 64  # the lowest-ranked return stays apart from "no return" (0)
RANK_LEVELS = 256  # luminance is compared on the 8-bit levels the sampler's images have

# The near fields estimate_near_field_m chooses among (m), and what it reads.
NEAR_FIELD_GRID_M = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)
SAME_SURFACE_LOG_STEP = (0.005, 0.1)  # |log range| step of neighbours on one surface
NEAR_FIELD_MAX_M = 10.0  # pairs whose nearer point is farther do not depend on the grid
MIN_NEAR_FIELD_PAIRS = 200  # fewer same-surface pairs: the spec's near_field_m instead


def rank_contrast(image: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Each valid pixel's percentile rank within the scan, mapped to [-1, 1].

    The darkest valid pixel is -1, the brightest +1, the median 0; equal values share their
    mean rank. Whatever the sensor's gain, the scene's light or the channel's units, every
    scan's values then have the same (uniform) distribution: only the ORDER of pixels is kept.

    Args:
        image: (H, W) float, sensor units.
        valid: (H, W) bool.

    Returns:
        (H, W) float32 in [-1, 1], 0 where invalid (and everywhere for a flat channel).
    """
    out = np.zeros(image.shape, np.float32)
    values = image[valid].astype(np.float64)
    if values.size < 2 or values.max() - values.min() <= 0:
        return out
    unique, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    # mean 0-based rank of each distinct value: the ranks it spans, averaged
    mean_rank = np.cumsum(counts) - 0.5 * (counts + 1)
    out[valid] = (2.0 * mean_rank[inverse] / (values.size - 1) - 1.0).astype(np.float32)
    return out


def luminance_ranks(luminance: np.ndarray) -> np.ndarray:
    """(H, W) L in [0, 1] (0 = no return) -> each return's rank among the image's returns, in
    [RANK_FLOOR, 1]; 0 stays 0.

    Levels are the nearest of `RANK_LEVELS` (the 8-bit images of the sampler); pixels of one
    level share their mean rank (as :func:`rank_contrast`). Any increasing change of L (a
    sensor's gain, gamma or exposure) gives the same ranks. float32 throughout.
    """
    lum = np.clip(np.asarray(luminance, np.float32), 0, 1)
    levels = np.rint(lum * np.float32(RANK_LEVELS - 1)).astype(np.int64)  # half to even
    counts = np.bincount(levels.ravel(), minlength=RANK_LEVELS).astype(np.float32)
    counts[0] = 0  # level 0: no return
    mean_rank = np.cumsum(counts, dtype=np.float32) - np.float32(0.5) * (counts + 1)
    share = mean_rank / np.float32(max(counts.sum() - 1, 1))  # 0 (lowest) .. 1 (highest)
    table = np.float32(RANK_FLOOR) + np.float32(1 - RANK_FLOOR) * np.clip(share, 0, 1)
    return np.where(levels > 0, table[levels], np.float32(0)).astype(np.float32)


def range_corrected(image: np.ndarray, rng: np.ndarray, near_field_m: float) -> np.ndarray:
    """(H, W) float32 `image` x max(range, near_field_m)^2: signal's inverse-square part undone
    beyond the near field."""
    gain = np.maximum(np.asarray(rng, np.float32), np.float32(near_field_m)) ** 2
    return (np.asarray(image, np.float32) * gain).astype(np.float32)


def estimate_near_field_m(signal: np.ndarray, rng: np.ndarray, valid: np.ndarray,
                          fallback_m: float) -> float:
    """The range (m, one of `NEAR_FIELD_GRID_M`) under which a scan's signal stops growing
    as 1/range^2, from the scan alone.

    Horizontally and vertically adjacent returns on one surface (their log ranges
    `SAME_SURFACE_LOG_STEP` apart: neither the same ray repeated nor an edge) see about the
    same reflectivity, so their step in log signal is the law's step in log range. For each
    candidate r0 the law ``signal ~ 1 / max(range, r0)^2`` predicts ``-2 (log max(r1, r0) -
    log max(r2, r0))``; the candidate with the least mean absolute miss over the pairs nearer
    than `NEAR_FIELD_MAX_M` is the scan's near field. A scan with fewer than
    `MIN_NEAR_FIELD_PAIRS` such pairs (or no positive signal) gets `fallback_m`.

    Args:
        signal: (H, W) float signal (any gain); rng: (H, W) range, metres; valid: (H, W) bool.
    """
    s, r = np.asarray(signal, np.float32), np.asarray(rng, np.float32)
    ok = np.asarray(valid, bool) & (s > 0) & (r > 0) & np.isfinite(s) & np.isfinite(r)
    log_s, log_r = np.log(np.where(ok, s, 1.0)), np.log(np.where(ok, r, 1.0))
    lo, hi, near_max = *(np.float32(v) for v in SAME_SURFACE_LOG_STEP), \
        np.float32(np.log(NEAR_FIELD_MAX_M))
    steps, first, second = [], [], []
    for a, b in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                 ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
        la, lb = log_r[a], log_r[b]
        d_r = np.abs(la - lb)
        pick = ok[a] & ok[b] & (d_r > lo) & (d_r < hi) & (np.minimum(la, lb) < near_max)
        steps.append((log_s[a] - log_s[b])[pick])
        first.append(la[pick])
        second.append(lb[pick])
    step, l1, l2 = (np.concatenate(x) for x in (steps, first, second))
    if step.size < MIN_NEAR_FIELD_PAIRS:
        return float(fallback_m)
    # log max(r, r0) = max(log r, log r0): no logarithm per candidate (r0 = 0: log r0 = -inf)
    misses = []
    for r0 in NEAR_FIELD_GRID_M:
        floor = np.float32(np.log(r0)) if r0 > 0 else np.float32(-np.inf)
        law = 2 * (np.maximum(l1, floor) - np.maximum(l2, floor))
        misses.append(np.abs(step + law).mean(dtype=np.float64))
    return float(NEAR_FIELD_GRID_M[int(np.argmin(misses))])


def scan_near_field_m(spec, image: np.ndarray, rng: np.ndarray, valid: np.ndarray) -> float:
    """The near field (m) the range-rank input of `spec` uses for one scan: the spec's fixed
    ``near_field_m``, or the scan's own (:func:`estimate_near_field_m`) when its
    ``near_field`` is "estimated"."""
    fixed = float(spec.near_field_m)
    if spec.near_field != "estimated":
        return fixed
    return estimate_near_field_m(image, rng, valid, fixed)


def range_rank(image: np.ndarray, rng: np.ndarray, valid: np.ndarray, near_field_m: float,
               correct: bool = True) -> np.ndarray:
    """(H, W) ranks in [RANK_FLOOR, 1] of `image` x max(range, near_field_m)^2 (of `image`
    alone when not `correct`); 0 where not `valid`. Ties share their mean rank."""
    values = np.asarray(image, np.float32)
    if correct:
        values = range_corrected(values, rng, near_field_m)
    share = (rank_contrast(values, valid) + 1.0) / 2.0  # 0 (lowest) .. 1 (highest)
    return np.where(valid, RANK_FLOOR + (1.0 - RANK_FLOOR) * share, 0.0).astype(np.float32)


def network_input(spec, channel: str, image: np.ndarray, rng: np.ndarray | None,
                  valid: np.ndarray, luminance: np.ndarray) -> np.ndarray:
    """(H, W) float32 input of the network for one scan.

    Args:
        spec: the checkpoint's :class:`~lidarenh.preprocess.colour.ColourSpec`.
        channel: the channel that gave L ("signal" or the fallback's name).
        image: that channel, float sensor units, at the resolution of `luminance`.
        rng: range in metres at that resolution (needed for "range_rank" of signal).
        valid: (H, W) bool, pixels with a return.
        luminance: (H, W) L in [0, 1], what "luminance" returns.
    """
    if spec.net_input == "luminance":
        return np.asarray(luminance, np.float32)
    if spec.net_input == "luminance_rank":
        return luminance_ranks(luminance)
    correct = channel == spec.luminance
    if correct and rng is None:
        raise ValueError("the range_rank network input needs the scan's range")
    near_field_m = scan_near_field_m(spec, image, rng, valid) if correct else 0.0
    return range_rank(image, rng, valid, near_field_m, correct)


def stored_spec(spec: dict | None, where: str = "model.json"):
    """A stored version-5 colour spec dict (a card's ``colour_spec``) as attributes, for
    :func:`needs_range` and :func:`image_input` without kornia; None for no spec. An older
    spec is converted with a one-line warning (:mod:`lidarenh.preprocess.colour_convert`)."""
    if not spec:
        return None
    return SimpleNamespace(**current_record({"spec": spec}, where)["spec"])


def needs_range(spec) -> bool:
    """Whether a colorizer of `spec` (a ColourSpec or its stored fields; None: none) needs the
    scan's channel and range with the image ("range_rank")."""
    return spec is not None and spec.net_input == "range_rank"


def sees_luminance(spec) -> bool:
    """Whether a colorizer of `spec` sees L itself (else an input made from it or the scan,
    which an exported graph takes as a second channel)."""
    return spec is None or spec.net_input == "luminance"


def image_input(spec, luminance: np.ndarray, source: tuple | None, where: str) -> np.ndarray:
    """(H, W) float32 what a colorizer of `spec` sees of a sampler image: `luminance` (L in
    [0, 1]) itself, its ranks, or :func:`source_input` of `source` for "range_rank"."""
    if needs_range(spec):
        return source_input(spec, source, where)
    if spec is not None and spec.net_input == "luminance_rank":
        return luminance_ranks(luminance)
    return np.asarray(luminance, np.float32)


def source_input(spec, source: tuple | None, where: str) -> np.ndarray:
    """:func:`network_input` of what the sampler hands a colorizer that :func:`needs_range`:
    `source` = (channel name, float image, range at the image's size); returns are the pixels
    with a range. None: LidarEnhError naming the colorizer `where`."""
    if source is None:
        raise fail(where, "the scan's signal and range with the image (a range_rank "
                   "colorizer)", "the image alone")
    channel, image, rng = source
    return network_input(spec, channel, image, rng, np.asarray(rng) > 0, None)
