"""Frame -> tracked keypoints -> native pixels -> point indices (the paper's Algorithm 1).

Per image kind, keypoints are detected on the frame's image and matched (MNN) against the same
kind's keypoints of the previous frame; only matched keypoints of the current frame are kept.
Keypoints of a super-resolved image sit on a grid `s` times finer; they are mapped to the
native pixel that contains them (``floor((x + 0.5) / s)``), columns wrapping around in azimuth.
The native pixel's ``point_index`` names the cloud point; a combination is the union of the
point indices of its image kinds (each point once), and the per-kind counts are kept.

On the first frame nothing can be tracked yet: all detected keypoints are used, so odometry
starts with a map.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lidarenh.io.frame import LidarFrame
from lidarenh.sampling.combos import Combination
from lidarenh.sampling.keypoints import Detector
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
    """Unique cloud point indices (int64, sorted) under native pixels (pixels without one: none)."""
    idx = frame.point_index[rows, cols]
    return np.unique(idx[idx >= 0])


def points_of(frame: LidarFrame, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """xyz (N, 3) float64 metres and time (N,) float64 in [0, 1] of the scan, for point indices.

    xyz comes from the source cloud when the frame kept it (``frame.points`` with x, y, z),
    else from the pixel the point landed on; time from the pixel's measurement column.
    """
    flat = frame.point_index.reshape(-1)
    order = np.argsort(flat, kind="stable")
    pos = np.searchsorted(flat[order], indices)
    pix = order[np.clip(pos, 0, len(flat) - 1)]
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
    """

    def __init__(
        self,
        detector: Detector,
        combos: list[Combination],
        prior_work: list[PriorWork] = (),
        max_distance: float | None = None,
    ):
        self.detector = detector
        self.combos = list(combos)
        self.prior_work = list(prior_work)
        self.max_distance = max_distance
        self.previous: dict[str, dict] = {}
        self.features: dict[str, dict] = {}  # kind -> this frame's features (+ "tracked" mask)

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
            pairs = match_features(prev, feats, self.max_distance)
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
        self.features = {}
        per_kind: dict[str, np.ndarray] = {}
        for kind in self.kinds():
            if kind not in images:
                continue
            feats = self.track(kind, images[kind], frame)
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
