"""Algorithm 1 over a recording: every model set's samplers on every frame, in one pass.

Each frame is enhanced once per model set; its samplers detect and MNN-track keypoints per
image kind and unite each combination's tracked points (lidarenh.sampling.sampler). What each
method keeps goes into its MethodRun, ready for KISS-ICP; with ground truth, the keypoints'
repeatability between consecutive frames is scored on the way.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from lidarenh.io.frame import LidarFrame
from lidarenh.odometry.progress import progress
from lidarenh.odometry.registration import MethodRun, kiss_times
from lidarenh.odometry.repeatability import repeatability, to_native
from lidarenh.odometry.settings import SamplingSettings
from lidarenh.sampling.combos import Combination
from lidarenh.sampling.enhance import Enhancer
from lidarenh.sampling.keypoints import make_detector
from lidarenh.sampling.neighbourhood import PriorWork
from lidarenh.sampling.sampler import KeypointSampler, points_of


@dataclass
class RecordingSamples:
    """What :func:`sample_recording` kept of a recording."""

    runs: dict[tuple[str, str], MethodRun] = field(default_factory=dict)  # (model, method)
    repeatability: dict = field(default_factory=lambda: defaultdict(list))  # (model, kind)
    stamps_ns: list[int] = field(default_factory=list)  # per frame
    raw_points: list[int] = field(default_factory=list)  # valid pixels per frame
    stage_seconds: dict = field(default_factory=lambda: defaultdict(float))  # enhance, ...

    def mean_repeatability(self) -> dict[str, float]:
        """``model/kind`` -> mean repeatability over frame pairs (kinds with scores only)."""
        return {
            f"{m}/{k}": float(np.nanmean(v)) for (m, k), v in self.repeatability.items() if len(v)
        }


def sample_recording(
    frames,
    models: list[tuple[str, Enhancer]],
    combos: list[Combination],
    prior_work: list[PriorWork],
    sampling: SamplingSettings,
    gt_at=None,
    desc: str = "",
    position: int = 0,
    total: int | None = None,
) -> RecordingSamples:
    """Run the samplers of every model set over `frames` (an iterable of LidarFrame).

    `gt_at(stamp_ns) -> (4, 4)` gives the ground-truth pose for repeatability (None: skip it).
    """
    samplers = build_samplers(models, combos, prior_work, sampling)
    prior_names = {p.name for p in prior_work}
    out = RecordingSamples()
    tracked = TrackedRepeatability(out.repeatability)
    for frame in progress(frames, total, desc, position):
        out.stamps_ns.append(frame.stamp_ns)
        pose = gt_at(frame.stamp_ns) if gt_at is not None else None
        out.raw_points.append(int(frame.valid.sum()))
        for (name, enhancer), sampler in zip(models, samplers, strict=True):
            samples = sample_frame(frame, enhancer, sampler, out.stage_seconds)
            add_samples(out.runs, name, frame, samples, enhancer, sampler, prior_names)
            tracked.add(name, frame, sampler.features, pose)
    out.stage_seconds = dict(out.stage_seconds)
    return out


def build_samplers(
    models: list[tuple[str, Enhancer]],
    combos: list[Combination],
    prior_work: list[PriorWork],
    sampling: SamplingSettings,
) -> list[KeypointSampler]:
    """One KeypointSampler per model set, all sharing one detector."""
    detector = make_detector(
        sampling.detector, max_keypoints=sampling.max_keypoints, weights=sampling.weights,
        detection_threshold=sampling.detection_threshold, pyramid_levels=sampling.pyramid_levels,
    )
    return [
        KeypointSampler(
            detector,
            # later model sets only add combos that use their models; native ones run once
            combos if i == 0 else [c for c in combos if c.needs_sr or c.needs_colour],
            prior_work if i == 0 else [],
            sampling.max_distance,
            sampling.min_similarity,
        )
        for i in range(len(models))
    ]


def sample_frame(
    frame: LidarFrame, enhancer: Enhancer, sampler: KeypointSampler, stages: dict
) -> dict:
    """method -> Sample (kept point indices, per-kind counts) of one frame; adds the enhance
    and detect/match seconds to `stages`."""
    t0 = time.perf_counter()
    images = enhancer(frame, sampler.kinds())
    t1 = time.perf_counter()
    samples = sampler(images, frame)
    t2 = time.perf_counter()
    stages["enhance"] += t1 - t0
    stages["detect_match"] += t2 - t1
    return samples


def add_samples(
    runs: dict,
    model: str,
    frame: LidarFrame,
    samples: dict,
    enhancer: Enhancer,
    sampler: KeypointSampler,
    prior_names: set[str],
) -> None:
    """Append one frame's kept points (xyz, t) and counts to each method's MethodRun."""
    for method, sample in samples.items():
        group = "prior" if method in prior_names else "combo"
        run = runs.setdefault((model, method), MethodRun(method, group, model))
        xyz, t = points_of(frame, sample.indices)
        run.clouds.append((xyz, kiss_times(frame, t)))
        run.points.append(len(sample.indices))
        # making this method's images (not the other methods') + detect/match of them
        run.seconds += enhancer.cost(sample.counts) + sum(
            sampler.seconds.get(k, 0.0) for k in sample.counts
        )
        for kind, n in sample.counts.items():
            run.counts[kind] += n


class TrackedRepeatability:
    """Repeatability of each model set's keypoints between consecutive frames, the motion
    between them taken from ground truth; appends to `scores[(model, kind)]`."""

    def __init__(self, scores: dict):
        self.scores = scores
        self.previous: dict[str, tuple[LidarFrame, dict, np.ndarray]] = {}  # model -> last

    def add(self, model: str, frame: LidarFrame, features: dict, pose: np.ndarray | None):
        """Score `features` (kind -> keypoints, image_shape) of `frame` at ground-truth `pose`
        (4, 4) against the model set's previous frame; nothing without a pose."""
        if pose is None:
            return
        if model in self.previous:
            before, feats_before, pose_before = self.previous[model]
            a_to_b = np.linalg.inv(pose_before) @ pose
            for kind, feats in features.items():
                if kind in feats_before:
                    fb = feats_before[kind]
                    kp_a = to_native(fb["keypoints"], fb["image_shape"], before.shape)
                    kp_b = to_native(feats["keypoints"], feats["image_shape"], frame.shape)
                    score = repeatability(kp_a, kp_b, before, frame, a_to_b).score
                    self.scores[(model, kind)].append(score)
        self.previous[model] = (frame, dict(features), pose)
