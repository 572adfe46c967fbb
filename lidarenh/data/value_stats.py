"""The value statistics of a model's training data: which units and range it learnt.

A checkpoint records them in its ``"lidarenh"`` dict as ``value_statistics`` (and ``lidarenh
export`` copies them into ``model.json``), so a consumer can see before running that a
recording's channel lies far outside them (:mod:`lidarenh.sampling.units`): the reference
signal model learnt photon counts (p99 in the hundreds to tens of thousands) and answers in that
scale when given KITTI remission in [0, 1]. The dict::

    {
        "format": 1,
        "of": "valid pixels of the training scans, each scan once, ...",
        "percentiles": [1, 50, 99],
        "normalization": {"channel": "signal", "transform": "log1p", "scale": 8192.0},
        "scale_invariant": False,   # True: the model maps every image to its own scale first
        "channels": {"signal": {"units": "sensor units",
                                "pooled": {"p1", "p50", "p99", "scans", "pixels"},
                                "sources": {recording name: {the same keys}}}},
    }

Percentiles are numpy's linear ones over at most :data:`PIXELS_PER_SCAN` valid pixels of each
scan (evenly strided, so the figures are reproducible and a long recording costs no memory).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from lidarenh.data.manifest import ScanRef

STATS_FORMAT = 1
PERCENTILES = (1, 50, 99)
PIXELS_PER_SCAN = 20_000
OF = (f"valid pixels of the training scans (the split after data.holdout), each scan once "
      f"(source_weights ignored), at most {PIXELS_PER_SCAN} per scan evenly strided")


def scan_sample(image: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """At most PIXELS_PER_SCAN of the valid pixels of (H, W) `image`, evenly strided, float64."""
    values = np.asarray(image)[np.asarray(valid, bool)]
    step = max(1, -(-values.size // PIXELS_PER_SCAN))  # ceil
    return values[::step].astype(np.float64)


def summary(values: list[np.ndarray] | np.ndarray, scans: int) -> dict:
    """{"p1", "p50", "p99", "scans", "pixels"} of the pooled `values` (sensor units)."""
    pooled = np.concatenate(values) if isinstance(values, list) else np.asarray(values)
    if pooled.size == 0:
        return {**{f"p{p}": None for p in PERCENTILES}, "scans": scans, "pixels": 0}
    found = np.percentile(pooled, PERCENTILES)
    return {**{f"p{p}": float(v) for p, v in zip(PERCENTILES, found, strict=True)},
            "scans": scans, "pixels": int(pooled.size)}


def channel_statistics(samples: Iterable[tuple[str, np.ndarray]]) -> dict:
    """``{"units", "pooled", "sources"}`` of one channel from (source name, scan_sample) pairs."""
    by_source: dict[str, list[np.ndarray]] = {}
    for name, values in samples:
        by_source.setdefault(name, []).append(values)
    every = [v for values in by_source.values() for v in values]
    return {"units": "sensor units",
            "pooled": summary(every, len(every)),
            "sources": {name: summary(values, len(values)) for name, values in by_source.items()}}


def value_statistics(channels: dict[str, dict], normalization: dict | None,
                     scale_invariant: bool = False, of: str = OF) -> dict:
    """The ``value_statistics`` dict of a checkpoint (see the module docstring)."""
    return {"format": STATS_FORMAT, "of": of, "percentiles": list(PERCENTILES),
            "normalization": dict(normalization) if normalization else None,
            "scale_invariant": bool(scale_invariant), "channels": channels}


def store_statistics(stores, scans, channels: list[str], normalization: dict | None,
                     scale_invariant: bool = False) -> dict:
    """The value statistics of `channels` over prepared `scans` ((store number, ScanRef)
    pairs, e.g. a datamodule's training split; repeats counted once); recordings lacking a
    channel are left out of it."""
    unique = list(dict.fromkeys((s, ref.recording, ref.index) for s, ref in scans))
    found = {}
    for channel in channels:
        samples = []
        for s, rec_id, index in unique:
            rec = stores[s].recording(rec_id)
            if channel not in rec.channels:
                continue
            ref = ScanRef(rec_id, index)
            samples.append((Path(rec.source).name, scan_sample(
                stores[s].image(ref, channel), stores[s].valid(ref, channel))))
        if samples:
            found[channel] = channel_statistics(samples)
    return value_statistics(found, normalization, scale_invariant)


def p99_span(stats: dict | None, channel: str) -> tuple[float, float] | None:
    """(smallest, largest) p99 among the training sources of `channel` (the pooled p99 twice
    when no source is listed); None when the statistics do not cover the channel."""
    entry = ((stats or {}).get("channels") or {}).get(channel)
    if not entry:
        return None
    p99s = [s["p99"] for s in (entry.get("sources") or {}).values() if s.get("p99") is not None]
    if not p99s and (entry.get("pooled") or {}).get("p99") is not None:
        p99s = [entry["pooled"]["p99"]]
    return (float(min(p99s)), float(max(p99s))) if p99s else None


def training_statistics(dm, scale_invariant: bool = False) -> dict:
    """``{"value_statistics": ...}`` of a datamodule's training split (its
    ``training_statistics()``), or {} without a set-up datamodule that measures them.

    `scale_invariant`: the network rescales every image itself (e.g.
    :class:`lidarenh.nets.scan_norm.ScanNormalized`), so the statistics say so whatever the
    datamodule's data are (the unit check then never refuses it).
    """
    measure = getattr(dm, "training_statistics", None)
    if measure is None or not getattr(dm, "stores", None):
        return {}
    stats = measure()
    return {"value_statistics": {**stats, "scale_invariant": True} if scale_invariant
            else stats}
