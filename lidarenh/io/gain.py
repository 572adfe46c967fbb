"""A recording whose signal is rescaled by a fixed gain: a sensor in other units than a model's.

A model trained on one sensor's signal answers in that sensor's units (photon counts for the
Ouster references); another sensor's signal (KITTI's HDL-64E remission in [0, 1]) lies
hundreds of times below them (lidarenh.sampling.units). One gain, measured on scans of the new
recording that are not scored, brings it into the model's range: ``PATH?signal_gain=585`` (or
``open_recording(path, signal_gain=585)``) multiplies the ``signal`` channel of every frame,
for training, the sampler and the judge alike. :func:`measured_gain` gives the gain that puts a
recording's median per-scan 99th percentile at a target (the model's training p99).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from lidarenh.errors import ConfigError
from lidarenh.io.frame import LidarFrame
from lidarenh.io.wrapped import WrappedRecording


def parse_gain(value, path) -> float:
    """A positive finite gain from an option value (a query string or a number)."""
    try:
        gain = float(value)
    except (TypeError, ValueError):
        gain = float("nan")
    if not np.isfinite(gain) or gain <= 0:
        raise ConfigError(f"{path}: signal_gain must be a positive number, found {value!r}")
    return gain


def scaled_frame(frame: LidarFrame, gain: float) -> LidarFrame:
    """`frame` with its signal multiplied by `gain` (a frame without signal is unchanged)."""
    if frame.signal is None:
        return frame
    return dataclasses.replace(frame, signal=(frame.signal * np.float32(gain)).astype(np.float32))


class WithGain(WrappedRecording):
    """A recording whose frames' signal is multiplied by `gain`."""

    def __init__(self, recording, gain: float):
        super().__init__(recording)
        self.gain = float(gain)

    def frame(self, frame: LidarFrame) -> LidarFrame:
        return scaled_frame(frame, self.gain)

    def describe(self) -> dict:
        facts = super().describe()
        facts["signal_gain"] = f"x{self.gain:g} (signal rescaled on reading)"
        return facts


def measured_gain(frames, target_p99: float) -> float | None:
    """The gain that puts the median over `frames` of each scan's signal p99 (valid pixels)
    at `target_p99`; None when no frame has signal."""
    p99s = []
    for frame in frames:
        if frame.signal is None:
            continue
        values = np.asarray(frame.signal)[frame.valid]
        if values.size:
            p99s.append(float(np.percentile(values, 99)))
    positive = [p for p in p99s if p > 0]
    return float(target_p99 / np.median(positive)) if positive else None
