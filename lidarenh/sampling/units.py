"""Say before running when a recording's channel is in other units than a model learnt.

A model trained on photon counts answers in photon counts: given KITTI remission in [0, 1]
the reference signal model scores 27 dB below bicubic (docs/reports/2026-12-24-signal-units.md).
Its checkpoint (and exported card) records the training data's value statistics
(:mod:`lidarenh.data.value_stats`); :func:`unit_mismatch` compares a recording's first scan
with them.

The rule: the recording's 99th percentile of valid pixels must lie within :data:`FACTOR` times
the span of the training sources' 99th percentiles (the reference signal model: BALM photon
counts 386 ... TIERS 8-bit x 256 65 280); outside it is a mismatch. Measured on the real
recordings (the report): BALM scans lie at most 2.3 times below that span, the city bag's
reflectivity 3.8 times, the OS0 lab scans inside it; KITTI remission (p99 0.64-0.68) 570-600
times below it. A model that rescales every image itself (the camera CARN-M
and the colorizers, whose input is the per-scan 8-bit image) is never a mismatch.
"""

from __future__ import annotations

import numpy as np

from lidarenh.data.value_stats import p99_span
from lidarenh.errors import LidarEnhError

FACTOR = 10.0  # how far outside the training p99 span a recording's p99 may lie


def recording_p99(image: np.ndarray, valid: np.ndarray) -> float | None:
    """The 99th percentile of the valid pixels of (H, W) `image`, None without any."""
    values = np.asarray(image)[np.asarray(valid, bool)]
    return float(np.percentile(values, 99)) if values.size else None


def unit_mismatch(model_info: dict, channel_image: np.ndarray, valid: np.ndarray, *,
                  recording: str = "the recording", channel: str | None = None,
                  model: str = "the model") -> str | None:
    """One sentence when `channel_image` lies far outside the model's training values, else None.

    Args:
        model_info: a checkpoint's ``"lidarenh"`` dict or an exported ``model.json`` card
            (both carry ``value_statistics`` and ``channel``); without statistics: None.
        channel_image: (H, W) float32 sensor units, the channel the model reads.
        valid: (H, W) bool, True = valid pixel.
        recording, channel, model: names for the sentence (`channel`: default the model's).
    """
    stats = model_info.get("value_statistics")
    channel = channel or model_info.get("channel") or "signal"
    if not stats or stats.get("scale_invariant"):
        return None
    span = p99_span(stats, model_info.get("channel") or channel)
    p99 = recording_p99(channel_image, valid)
    if span is None or p99 is None:
        return None
    lo, hi = span
    if lo / FACTOR <= p99 <= hi * FACTOR:
        return None
    trained = f"{lo:.4g}" if lo == hi else f"{lo:.4g} to {hi:.4g}"
    if p99 <= 0:
        far = "all zero, unlike"
    else:
        far = f"{lo / p99:.3g} times below" if p99 < lo else f"{p99 / hi:.3g} times above"
    fix = "rescale the channel or fine-tune"
    if channel == "signal" and p99 > 0:  # the gain that puts it mid-span (lidarenh.io.gain)
        fix = (f"rescale the channel (e.g. RECORDING?signal_gain={np.sqrt(lo * hi) / p99:.3g}, "
               f"measured on this scan) or fine-tune")
    return (f"{recording}: its {channel} (p99 {p99:.4g} of its valid pixels) is {far} what "
            f"{model} was trained on (p99 {trained} in sensor units): a unit mismatch, the "
            f"model would answer in its training scale; {fix}")


def models_mismatch(models, frame, recording: str, signal_channel: str = "signal") -> list[str]:
    """The unit-mismatch sentences of SR models (``channel``, ``info``, ``path``) on `frame`."""
    from lidarenh.data.store import channel_valid

    found = []
    for model in models:
        channel = getattr(model, "channel", None)
        name = signal_channel if channel == "signal" else channel
        if not name or getattr(frame, name, None) is None:
            continue
        valid = channel_valid(frame, name)
        text = unit_mismatch(model.info or {}, frame.channel(name), valid, recording=recording,
                             channel=name, model=str(model.path))
        if text:
            found.append(text)
    return found


def check_judge_units(label: str, frame, enhancers, allow: bool) -> list[str]:
    """The judge's check before any work on a recording: LidarEnhError with the first
    mismatch of any model set's SR models on `frame`, unless `allow` (then the sentences come
    back, as notes for the results)."""
    found = []
    for _, enhancer in enhancers:
        found += models_mismatch(enhancer.super_resolvers.values(), frame, label,
                                 enhancer.signal_channel)
    found = list(dict.fromkeys(found))  # a model in several model sets: once
    if found and not allow:
        raise LidarEnhError(f"{found[0]} (allow_unit_mismatch: true in the recording's entry "
                            f"runs it anyway)")
    return found
