"""Frame -> tracked keypoints -> native pixels -> point indices (the paper's Algorithm 1).

Per image kind, keypoints are detected on the frame's image and matched (MNN) against the same
kind's keypoints of the previous frame; only matched keypoints of the current frame are kept.
Keypoints of a super-resolved image sit on a grid `s` times finer; they are mapped to the
native pixel that contains them (``floor((x + 0.5) / s)``), columns wrapping around in azimuth.
The native pixel's ``point_index`` names the cloud point (and, for an unorganized cloud, its
second-return layer ``second_index`` a second one); a combination is the union of the
point indices of its image kinds (each point once), and the per-kind counts are kept.

On the first frame nothing can be tracked yet: all detected keypoints are used, so odometry
starts with a map.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.frame import LidarFrame
from lidarenh.runtime import load_exported
from lidarenh.sampling.combos import (
    IMAGE_KINDS,
    Combination,
    combos_from_mapping,
    load_combos,
    paper_combos,
)
from lidarenh.sampling.enhance import Enhancer, load_colorizer, load_super_resolver
from lidarenh.sampling.keypoints import Detector, make_detector
from lidarenh.sampling.matching import match_features
from lidarenh.sampling.neighbourhood import PriorWork, neighbourhood_pixels


def native_pixels(
    keypoints: np.ndarray, image_shape: tuple[int, ...], frame_shape: tuple[int, int]
):
    """Native (row, col) int64 pixels of (N, 2) x/y keypoints found on an image of `image_shape`.

    The scale is image height / frame height (1 for native images, 2 for ``*_2r``).
    """
    h, w = frame_shape
    scale_y = image_shape[0] / h
    scale_x = image_shape[1] / w
    cols = np.floor((keypoints[:, 0] + 0.5) / scale_x).astype(np.int64) % w
    rows = np.clip(np.floor((keypoints[:, 1] + 0.5) / scale_y).astype(np.int64), 0, h - 1)
    return rows, cols


def pixel_point_indices(frame: LidarFrame, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Unique cloud point indices (int64, sorted) under native pixels (pixels without one:
    none), of both layers of an unorganized cloud's image (``LidarFrame.second_index``)."""
    return frame.indices_under(rows, cols)


def points_of(frame: LidarFrame, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """xyz (N, 3) float64 metres and time (N,) float64 in [0, 1] of the scan, for point indices.

    xyz comes from the source cloud when the frame kept it (``frame.points`` with x, y, z),
    else from the pixel the point landed on; time from the pixel's measurement column.
    """
    pix = frame.pixel_of(indices)
    pts = frame.points
    if pts is not None and pts.dtype.names and {"x", "y", "z"} <= set(pts.dtype.names):
        p = pts.reshape(-1)[indices]
        xyz = np.stack([p["x"], p["y"], p["z"]], axis=1).astype(np.float64)
    else:
        xyz = frame.xyz.reshape(-1, 3)[pix].astype(np.float64)
    mcol = frame.geometry.measurement_columns().reshape(-1)[pix]
    period = 1.0 / frame.geometry.frequency_hz
    t = np.clip(frame.timestamps[mcol] / period, 0.0, 1.0)
    return xyz, t


@dataclass
class Sample:
    """Points chosen for one method in one frame."""

    indices: np.ndarray  # (N,) int64 unique point indices
    counts: dict[str, int] = field(default_factory=dict)  # image kind -> points it contributed


class KeypointSampler:
    """Stateful Algorithm 1 over a stream of frames.

    Args:
        detector: dict-in/dict-out detector (keypoints.py).
        combos: combinations to sample.
        prior_work: k_j neighbourhood baselines (on rng and sig keypoints).
        max_distance: optional descriptor distance bound for MNN matches.
        min_similarity: optional cosine-similarity bound: float descriptors (ALIKED) are then
            MNN-matched by cosine similarity above it (see matching.mnn_match).
    """

    def __init__(
        self,
        detector: Detector,
        combos: list[Combination],
        prior_work: list[PriorWork] = (),
        max_distance: float | None = None,
        min_similarity: float | None = None,
    ):
        self.detector = detector
        self.combos = list(combos)
        self.prior_work = list(prior_work)
        self.max_distance = max_distance
        self.min_similarity = min_similarity
        self.previous: dict[str, dict] = {}
        self.features: dict[str, dict] = {}  # kind -> this frame's features (+ "tracked" mask)
        self.seconds: dict[str, float] = {}  # kind -> this frame's detect + match time

    def kinds(self) -> list[str]:
        """Image kinds the combos and prior-work baselines need, in first-use order."""
        kinds = [k for c in self.combos for k in c.images]
        if self.prior_work:
            kinds += ["rng", "sig"]
        return list(dict.fromkeys(kinds))

    def track(self, kind: str, image: np.ndarray, frame: LidarFrame) -> dict:
        """Detect on `image`, MNN-match with the previous frame's `kind`; adds ``tracked`` (N,).

        Keypoints whose native pixel has no return are dropped before matching: detectors fire
        on the edge between returns and empty pixels, and such a keypoint names no point.
        """
        feats = self.detector({"image": image})
        rows, cols = native_pixels(feats["keypoints"], image.shape[:2], frame.shape)
        on_point = frame.point_index[rows, cols] >= 0
        feats = {k: v[on_point] for k, v in feats.items()}
        prev = self.previous.get(kind)
        tracked = np.zeros(len(feats["keypoints"]), bool)
        if prev is None:
            tracked[:] = True  # first frame: nothing to track against, keep everything
        else:
            pairs = match_features(prev, feats, self.max_distance, self.min_similarity)
            tracked[pairs[:, 1]] = True
        feats["tracked"] = tracked
        feats["image_shape"] = image.shape[:2]
        self.previous[kind] = feats
        return feats

    def __call__(self, images: dict[str, np.ndarray], frame: LidarFrame) -> dict[str, Sample]:
        """Sample one frame. `images` maps image kind -> image (only the kinds that exist).

        Returns: method name -> Sample, for every combo whose kinds are all in `images` and
        every prior-work baseline when rng and sig are.
        """
        self.features, self.seconds = {}, {}
        per_kind: dict[str, np.ndarray] = {}
        for kind in self.kinds():
            if kind not in images:
                continue
            start = time.perf_counter()
            feats = self.track(kind, images[kind], frame)
            self.seconds[kind] = time.perf_counter() - start
            self.features[kind] = feats
            kp = feats["keypoints"][feats["tracked"]]
            rows, cols = native_pixels(kp, feats["image_shape"], frame.shape)
            per_kind[kind] = pixel_point_indices(frame, rows, cols)
        out: dict[str, Sample] = {}
        for combo in self.combos:
            if all(k in per_kind for k in combo.images):
                parts = [per_kind[k] for k in combo.images]
                out[combo.name] = Sample(
                    np.unique(np.concatenate(parts)), {k: len(per_kind[k]) for k in combo.images}
                )
        for prior in self.prior_work:
            if "rng" in self.features and "sig" in self.features:
                out[prior.name] = self._prior(prior, frame)
        return out

    def _prior(self, prior: PriorWork, frame: LidarFrame) -> Sample:
        """Prior work (Zhang et al. 2023): k x k pixels around tracked keypoints of each image."""
        parts, counts = [], {}
        for kind, size in (("rng", prior.rng), ("sig", prior.sig)):
            feats = self.features[kind]
            kp = feats["keypoints"][feats["tracked"]]
            rows, cols = native_pixels(kp, feats["image_shape"], frame.shape)
            rows, cols = neighbourhood_pixels(rows, cols, size, frame.shape)
            parts.append(pixel_point_indices(frame, rows, cols))
            counts[kind] = len(parts[-1])
        return Sample(np.unique(np.concatenate(parts)), counts)


def resolve_combo(combo, combos=None) -> Combination:
    """A Combination from a name (looked up in `combos`: YAML path or mapping; default the
    paper's comb_0..comb_6 and the extra native / range-only ones), a list of image kinds, or
    a Combination."""
    if isinstance(combo, Combination):
        return combo
    if not isinstance(combo, str):
        return Combination("custom", tuple(combo))
    if combos is None:
        table = paper_combos()
    elif isinstance(combos, dict):
        table = combos_from_mapping(combos)
    else:
        table = load_combos(combos)
    found = [c for c in table if c.name == combo]
    if not found:
        raise ConfigError(
            f"combination {combo!r}: expected one of {', '.join(c.name for c in table)}"
        )
    return found[0]


class Sampler:
    """Algorithm 1 for ONE combination over a stream of frames: ``sampler(frame) -> indices``.

    Calling it on consecutive frames tracks keypoints from the previous call (the first call
    keeps every detected keypoint, as in :class:`KeypointSampler`); :meth:`reset` starts a new
    stream. The models come from checkpoints (:meth:`from_checkpoints`, in-process torch) or
    from ``lidarenh export`` folders (:meth:`from_exported`, onnxruntime or TorchScript, no
    Lightning or training code); both give the same indices up to the export parity tolerance.

    Args:
        enhancer: makes the image kinds (:class:`lidarenh.sampling.enhance.Enhancer`).
        combo: the combination whose points are returned.
        detector: dict-in/dict-out keypoint detector.
        max_distance: optional descriptor distance bound for MNN matches.
        min_similarity: optional cosine MNN bound for float descriptors (ALIKED: 0.8).

    Attributes:
        last: the :class:`Sample` of the latest call (indices and per-kind counts).
    """

    def __init__(
        self, enhancer, combo: Combination, detector: Detector, max_distance: float | None = None,
        min_similarity: float | None = None,
    ):
        self.enhancer, self.combo, self.detector = enhancer, combo, detector
        self.max_distance, self.min_similarity = max_distance, min_similarity
        self.reset()

    def reset(self) -> None:
        """Forget the previous frame (the next call starts a new stream)."""
        self.keypoint_sampler = KeypointSampler(
            self.detector, [self.combo], (), self.max_distance, self.min_similarity
        )
        self.last: Sample | None = None

    def __call__(self, frame: LidarFrame) -> np.ndarray:
        """(N,) int64 sorted unique indices into the frame's cloud (``frame.points`` when
        it has one) of the points under this frame's tracked keypoints."""
        images = self.enhancer(frame, self.keypoint_sampler.kinds())
        samples = self.keypoint_sampler(images, frame)
        if self.combo.name not in samples:
            channels = {"range"} | (
                {"signal"} if "sig" in self.enhancer.available(frame) else set()
            )
            why = self.combo.missing(
                channels, bool(self.enhancer.super_resolvers), self.enhancer.colorizer is not None
            )
            raise LidarEnhError(
                f"{frame.source or 'frame'} scan {frame.index}: combination {self.combo.name} "
                f"cannot be sampled ({why or 'an image kind is missing'})"
            )
        self.last = samples[self.combo.name]
        return self.last.indices

    def keypoints(self, frame: LidarFrame) -> dict[str, dict[str, np.ndarray]]:
        """Image kind -> the latest call's tracked keypoints: ``xy`` (N, 2) float32 in native
        pixels (super-resolved coordinates divided by the scale, pixel centres at integers)
        and ``point`` (N,) int64, the cloud point under each (every tracked keypoint has one).
        """
        out = {}
        for kind, feats in self.keypoint_sampler.features.items():
            kp = feats["keypoints"][feats["tracked"]]
            sy = feats["image_shape"][0] / frame.shape[0]
            sx = feats["image_shape"][1] / frame.shape[1]
            xy = np.stack([(kp[:, 0] + 0.5) / sx - 0.5, (kp[:, 1] + 0.5) / sy - 0.5], axis=1)
            rows, cols = native_pixels(kp, feats["image_shape"], frame.shape)
            out[kind] = {
                "xy": xy.astype(np.float32).reshape(-1, 2),
                "point": frame.point_index[rows, cols],
            }
        return out

    @classmethod
    def from_exported(cls, *folders, combo="comb_3", detector="orb", **options) -> Sampler:
        """A sampler whose models are ``lidarenh export`` folders (see :meth:`_build`)."""
        return cls._build([load_exported(f) for f in folders], combo, detector, **options)

    @classmethod
    def from_checkpoints(cls, *checkpoints, combo="comb_3", detector="orb", **options) -> Sampler:
        """A sampler whose models are training checkpoints, run in-process with torch."""
        from lidarenh.checkpoint import read_checkpoint  # deferred: torch, for checkpoints only

        models = []
        for path in checkpoints:
            kind = (read_checkpoint(path).get("lidarenh") or {}).get("kind")
            models.append(load_colorizer(path) if kind == "colorize" else load_super_resolver(path))
        return cls._build(models, combo, detector, **options)

    @classmethod
    def _build(
        cls,
        models,
        combo,
        detector,
        *,
        combos=None,
        max_keypoints: int = 500,
        weights: str | None = None,
        max_distance: float | None = None,
        signal_channel: str = "signal",
        preprocess: dict | None = None,
        detection_threshold: float | None = None,
        min_similarity: float | None = None,
        pyramid_levels: int | None = None,
    ) -> Sampler:
        """Sort `models` into SR (one per channel) and colorizer (at most one), check that
        they can make `combo`'s image kinds, and build the detector.

        Args:
            combo: name (in `combos`, default the paper's), list of image kinds or Combination.
            detector: a name from keypoints.DETECTORS (with `max_keypoints`, `weights`,
                `detection_threshold`, `pyramid_levels`) or a detector object.
            min_similarity: cosine MNN bound for float descriptors (the paper's ALIKED: 0.8).
            signal_channel, preprocess: as in :class:`~lidarenh.sampling.enhance.Enhancer`.
        """
        combo = resolve_combo(combo, combos)
        resolvers, colorizer = {}, None
        for model in models:
            if model.info.get("kind") == "sr":
                first = resolvers.get(model.channel)
                if first is not None:
                    raise ConfigError(
                        f"{model.path}: a second super-resolution model for "
                        f"{model.channel} (the first is {first.path})"
                    )
                resolvers[model.channel] = model
            elif colorizer is not None:
                raise ConfigError(
                    f"{model.path}: a second colorization model (the first is {colorizer.path})"
                )
            else:
                colorizer = model
        # SR models are keyed by what they super-resolve: range, or the image used as signal
        need_sr = {IMAGE_KINDS[k][0] for k in combo.images if IMAGE_KINDS[k][1]}
        for channel in sorted(need_sr - set(resolvers)):
            raise ConfigError(
                f"combination {combo.name} needs a super-resolution model for "
                f"{channel}, the models given have {sorted(resolvers) or 'none'}"
            )
        if combo.needs_colour and colorizer is None:
            raise ConfigError(f"combination {combo.name} needs a colorization model, none given")
        if isinstance(detector, str):
            detector = make_detector(detector, max_keypoints=max_keypoints, weights=weights,
                                     detection_threshold=detection_threshold,
                                     pyramid_levels=pyramid_levels)
        enhancer = Enhancer(resolvers, colorizer, signal_channel, dict(preprocess or {}))
        return cls(enhancer, combo, detector, max_distance, min_similarity)
