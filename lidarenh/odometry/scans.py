"""A recording opened for the downstream score: its scans, its ground truth, notes on both.

Everything that can stop a run (too few scans, ground truth not covering the scans) is
checked here, before any sampling; what only limits it (no ground truth, no point times,
combinations that cannot run) becomes one note each.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

import numpy as np

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.frame import LidarFrame
from lidarenh.io.sources import open_recording
from lidarenh.odometry.registration import has_point_times
from lidarenh.odometry.settings import RecordingSpec
from lidarenh.sampling.combos import Combination
from lidarenh.sampling.enhance import Enhancer
from lidarenh.sampling.neighbourhood import PriorWork


@dataclass
class OdometryRecording:
    """An opened recording, cut to the scans evaluated."""

    spec: RecordingSpec
    source: object  # open_recording's result: len(), [i] -> LidarFrame, .ground_truth
    scans: int  # scans evaluated (spec.max_scans or all)
    first: LidarFrame  # the first evaluated scan, for the channel and point-time checks
    notes: list[str] = field(default_factory=list)
    start: int = 0  # index in `source` of the first evaluated scan (spec.first_scan)
    stride: int = 1  # every stride-th scan from `start` (spec.stride)

    @property
    def label(self) -> str:
        return self.spec.label

    @property
    def ground_truth(self):
        """The recording's Trajectory (poses in metres), or None."""
        return self.source.ground_truth

    def frames(self) -> Iterator[LidarFrame]:
        """The evaluated scans in order, decoded one at a time."""
        return (self.frame(i) for i in range(self.scans))

    def frame(self, i: int) -> LidarFrame:
        """The i-th evaluated scan (0 = the first), decoded."""
        return self.source[self.start + i * self.stride]

    def pose_at(self, stamp_ns: int) -> np.ndarray:
        """Ground-truth pose (4, 4) at one scan stamp (the recording must have ground truth)."""
        return self.ground_truth.at([stamp_ns], tolerance_s=self.spec.gt_tolerance_s)[0]

    def relative_ground_truth(self, stamps_ns: list[int]) -> np.ndarray | None:
        """Ground-truth poses (N, 4, 4) at the stamps, relative to the first; None without."""
        if self.ground_truth is None:
            return None
        gt_poses = self.ground_truth.at(stamps_ns, tolerance_s=self.spec.gt_tolerance_s)
        return np.linalg.inv(gt_poses[0]) @ gt_poses


def expand_path(path: str | None, what: str) -> str | None:
    """`path` with ``$VAR`` / ``${VAR}`` and ``~`` expanded (configs/eval/kitti.yaml names
    ``${KITTI_ROOT}``); ConfigError naming the variable when one is not set."""
    if path is None:
        return None
    out = os.path.expanduser(os.path.expandvars(path))
    unset = re.findall(r"\$\{?([A-Za-z_][A-Za-z0-9_]*)", out)
    if unset:
        raise ConfigError(f"recording {what} {path}: expected the environment variable "
                          f"{unset[0]} to be set (export {unset[0]}=/path/to/the/data), "
                          "found it unset")
    return out


def open_for_odometry(spec: RecordingSpec, deskew: bool) -> OdometryRecording:
    """Open `spec`, check it has 2+ scans and ground truth overlapping them (when it has any).

    Raises LidarEnhError (one sentence) otherwise.
    """
    source = open_recording(
        expand_path(spec.path, "path"),
        ground_truth=expand_path(spec.ground_truth, "ground_truth"),
        gt_tolerance_s=spec.gt_tolerance_s,
        **spec.options,
    )
    start = spec.first_scan
    if not 0 <= start < len(source):
        raise LidarEnhError(f"{spec.path}: expected first_scan in 0..{len(source) - 1}, "
                            f"found {start}")
    if spec.stride < 1:
        raise LidarEnhError(f"{spec.path}: expected stride >= 1, found {spec.stride}")
    drop_unreadable(source, start, spec.stride, spec.max_scans)
    left = -(-(len(source) - start) // spec.stride)  # scans from `start`, every stride-th
    n = left if spec.max_scans is None else min(left, spec.max_scans)
    if n < 2:
        raise LidarEnhError(f"{spec.path}: expected at least 2 scans for odometry, found {n}")
    rec = OdometryRecording(spec, source, n, source[start], start=start, stride=spec.stride)
    if deskew and not has_point_times(rec.first):
        rec.notes.append(
            f"{rec.label}: the clouds carry no per-point time, so scans are not deskewed"
        )
    if rec.ground_truth is None:
        rec.notes.append(f"{rec.label}: no ground truth, so odometry is reported without errors")
    else:
        ground_truth_poses(source, spec, [rec.first.stamp_ns, rec.frame(n - 1).stamp_ns])
    return rec


def drop_unreadable(source, start: int, stride: int, max_scans: int | None) -> None:
    """Leave out of a folder of clouds the evaluated scans (every `stride`-th from `start`,
    at most `max_scans`) that do not read or cannot become images, one warning each, before
    any pass over the scans (sampling, budgets and baselines each read them again: all must
    see the same scans). The scans after one left out move up; those that move into the
    evaluated ones are read too. Other recordings are left as they are."""
    if not callable(getattr(source, "drop_unreadable", None)):
        return
    checked: set = set()
    while True:
        picks = [i for i in range(start, len(source), stride)[:max_scans]
                 if source.files[i] not in checked]
        checked.update(source.files[i] for i in picks)
        if not picks or not source.drop_unreadable(picks):
            return


def ground_truth_poses(recording, spec: RecordingSpec, stamps_ns: list[int]) -> np.ndarray | None:
    """Ground-truth poses at the scan stamps, or None when the recording has none.

    Raises LidarEnhError (one sentence) when the ground truth does not cover the scans.
    """
    gt = recording.ground_truth
    if gt is None:
        return None
    stamps = np.asarray(stamps_ns, np.int64)
    overlap = (stamps >= gt.stamps_ns[0] - spec.gt_tolerance_s * 1e9) & (
        stamps <= gt.stamps_ns[-1] + spec.gt_tolerance_s * 1e9
    )
    if not overlap.any():
        raise LidarEnhError(
            f"{spec.ground_truth or spec.path}: expected ground truth overlapping the scans "
            f"({stamps[0] * 1e-9:.3f}-{stamps[-1] * 1e-9:.3f} s), found poses at "
            f"{gt.stamps_ns[0] * 1e-9:.3f}-{gt.stamps_ns[-1] * 1e-9:.3f} s"
        )
    return gt.at(stamps, tolerance_s=spec.gt_tolerance_s)


def with_signal_channel(
    rec: OdometryRecording, enhancers: list[tuple[str, Enhancer]]
) -> list[tuple[str, Enhancer]]:
    """The enhancers reading the recording's own signal channel, when its spec names one."""
    channel = rec.spec.signal_channel
    if not channel or channel == enhancers[0][1].signal_channel:
        return enhancers
    rec.notes.append(f"{rec.label}: {channel} is the signal image (sig and its kinds)")
    return [(name, replace(enh, signal_channel=channel)) for name, enh in enhancers]


def note_skipped(
    rec: OdometryRecording,
    enhancers: list[tuple[str, Enhancer]],
    combos: list[Combination],
    prior_work: list[PriorWork],
) -> None:
    """One note per combination (and prior work) that cannot run on this recording."""
    for i, (model, enhancer) in enumerate(enhancers):
        have = enhancer.available(rec.first)
        channels = {"range"} | ({"signal"} if "sig" in have else set())
        for combo in combos:
            if not set(combo.images) <= have:
                need_sr = {c for c in combo.channels if combo.needs_sr}
                why = combo.missing(
                    channels,
                    need_sr <= set(enhancer.super_resolvers),
                    enhancer.colorizer is not None,
                )
                rec.notes.append(
                    f"{rec.label}: {combo.name} not run for model set {model!r} ({why})"
                )
        if i == 0 and prior_work and not {"rng", "sig"} <= have:
            rec.notes.append(
                f"{rec.label}: prior work {', '.join(p.name for p in prior_work)} not run "
                f"(channel {enhancer.signal_channel} absent)"
            )
