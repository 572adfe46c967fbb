"""Consecutive-frame SR pairs with pixel correspondences, for the downstream-aware objective.

Each sample is the SR pair of scan t (the keys of :class:`lidarenh.data.datasets.SRPairs`), the
SR pair of scan t + 1 of the same recording cropped at the same place (``*_next``), and where
each pixel of t's crop lies in t + 1's crop (lidarenh.data.correspondence). The relative pose
comes from the recording's trajectory: its own ground truth (the simulator's poses, a bag's
mocap topic, a cloud folder's pose file) or a trajectory file given for it, e.g. its KISS-ICP
estimate (lidarenh.odometry.pose_estimate.estimate_trajectory; :func:`recording_poses`). The
training objective (lidarenh.training.repeatability_loss) makes keypoint responses and
descriptors of the two enhanced images agree at corresponding pixels.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from lidarenh.data.correspondence import pixel_correspondence
from lidarenh.data.crop import crop_wrapped, random_crop_origin
from lidarenh.data.datasets import CROP_TRIES, SRPairs
from lidarenh.data.store import PreparedStore, ScanRef, StoredRecording
from lidarenh.errors import ConfigError
from lidarenh.io.sources import open_recording
from lidarenh.io.trajectory import read_trajectory
from lidarenh.preprocess.degrade import degrade


def recording_poses(rec: StoredRecording, pose_file: str | Path | None = None,
                    tolerance_s: float = 0.05) -> tuple[np.ndarray, str] | None:
    """(N, 4, 4) world <- sensor poses at a stored recording's scan stamps, and their source.

    Args:
        rec: the store's entry (its ``source`` is opened for its own ground truth).
        pose_file: a trajectory file (TUM, KITTI, TIERS csv, pose folder) used instead, e.g.
            KISS-ICP's estimate of the recording; stamps associated by nearest stamp.
        tolerance_s: largest gap between a scan stamp and the trajectory.

    Returns:
        (poses, source text), or None when the recording has no ground truth and no file.
    """
    if pose_file is not None:
        trajectory = read_trajectory(pose_file, stamps_ns=rec.stamps_ns)
        where = f"trajectory file {pose_file}"
    else:
        if not Path(rec.source).exists():
            return None
        trajectory = open_recording(rec.source).ground_truth
        if trajectory is None:
            return None
        where = f"ground truth of {Path(rec.source).name} ({trajectory.frame})"
    return trajectory.at(rec.stamps_ns, tolerance_s), where


def consecutive(scans: Sequence[tuple[int, ScanRef]]) -> list[tuple[int, ScanRef]]:
    """The scans of `scans` whose next scan (same recording, index + 1) is among them too."""
    have = set(scans)
    return [(s, ref) for s, ref in dict.fromkeys(scans)
            if (s, ScanRef(ref.recording, ref.index + 1)) in have]


def next_scan_matches(store: PreparedStore, ref: ScanRef,
                      poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Full-frame (xy (H, W, 2), valid (H, W)) of stored scan `ref` into the next scan of its
    recording (:func:`lidarenh.data.correspondence.pixel_correspondence`), `poses` (N, 4, 4)
    world <- sensor per scan of that recording."""
    rec = store.recording(ref.recording)
    nxt = ScanRef(ref.recording, ref.index + 1)
    a_to_b = np.linalg.inv(poses[ref.index]) @ poses[nxt.index]
    return pixel_correspondence(store.image(ref, "range"), store.image(nxt, "range"),
                                rec.sensor, a_to_b)


def window_matches(xy: np.ndarray, matched: np.ndarray, window: tuple[int, int, bool],
                   width: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Correspondences cut to a sample window -> ones inside the same window of t + 1.

    Args:
        xy: (h, w, 2) t + 1's full-frame column / row of each pixel of t's window.
        matched: (h, w) bool, where `xy` holds a correspondence.
        window: (row0, col0, flip) both frames were cut at (ScanCrops.cut).
        width: columns of the full frame (columns wrap).

    Returns:
        match_xy (2, h, w) float32 x / y in t + 1's window (0 where not valid), match_valid
        (1, h, w) bool: matched and inside the window.
    """
    row0, col0, flip = window
    h, w = matched.shape
    x = (xy[..., 0] - col0) % width
    if flip:
        x = (w - 1) - x
    y = xy[..., 1] - row0
    inside = matched & (x >= 0) & (x <= w - 1) & (y >= 0) & (y <= h - 1)
    match = np.stack([np.where(inside, x, 0), np.where(inside, y, 0)]).astype(np.float32)
    return torch.from_numpy(match), torch.from_numpy(np.ascontiguousarray(inside))[None]


def posed_pairs(scans: Sequence[tuple[int, ScanRef]],
                poses: dict[tuple[int, str], np.ndarray]) -> list[tuple[int, ScanRef]]:
    """The scans of `scans` that start a pair: the next scan is among them and the recording
    has poses; ConfigError when none does."""
    pairs = [(s, ref) for s, ref in consecutive(scans) if (s, ref.recording) in poses]
    if not pairs:
        raise ConfigError(
            "frame pairs: no two consecutive training scans of a recording with poses "
            "(give a recording with ground truth, or pose_files)"
        )
    return pairs


class PairMatches:
    """Full-frame correspondences of stored scans into their next scans, computed once each.

    Args:
        stores: the prepared stores.
        poses: (store number, recording id) -> (N, 4, 4) world <- sensor poses per scan.
    """

    def __init__(self, stores: Sequence[PreparedStore],
                 poses: dict[tuple[int, str], np.ndarray]) -> None:
        self.stores, self.poses = list(stores), poses
        self._cache: dict[tuple[int, ScanRef], tuple[np.ndarray, np.ndarray]] = {}

    def __call__(self, s: int, ref: ScanRef) -> tuple[np.ndarray, np.ndarray]:
        """(xy (H, W, 2), valid (H, W)) of scan `ref` of store `s` into the next one."""
        key = (s, ref)
        if key not in self._cache:
            self._cache[key] = next_scan_matches(self.stores[s], ref,
                                                 self.poses[(s, ref.recording)])
        return self._cache[key]


class FramePairs(SRPairs):
    """SR pairs of scans t and t + 1 with t's pixel correspondences in t + 1.

    A sample holds SRPairs' keys for scan t and for scan t + 1 (``lr_next``, ``hr_next``,
    ``lr_mask_next``, ``hr_mask_next``), both cropped (and flipped) alike, and
        ``match_xy`` (2, H, W) float32: x (column, float) and y (row) in t + 1's crop of each
        pixel of t's crop; ``match_valid`` (1, H, W) bool: t has a return there, t + 1 sees the
        same surface, and it lies inside t + 1's crop.

    Args:
        poses: (store number, recording id) -> (N, 4, 4) world <- sensor poses per scan.
        scans: candidate first scans; only those whose next scan is in the list and whose
            recording has poses are kept (:func:`consecutive`).
        Others: see :class:`~lidarenh.data.datasets.SRPairs`.
    """

    def __init__(self, stores: Sequence[PreparedStore], scans: Sequence[tuple[int, ScanRef]],
                 poses: dict[tuple[int, str], np.ndarray], channel: str = "range",
                 scale: int = 2, degradation: str = "area", **options) -> None:
        super().__init__(stores, posed_pairs(scans, poses), channel, scale, degradation,
                         **options)
        self.poses = poses
        self.matches = PairMatches(self.stores, poses)

    def __getitem__(self, item: int) -> dict:
        s, ref = self.scans[item % len(self.scans)]
        store, nxt = self.stores[s], ScanRef(ref.recording, ref.index + 1)
        xy, matched = self.matches(s, ref)
        c = self.channel
        images = {
            "a": store.image(ref, c), "a_valid": store.valid(ref, c),
            "b": store.image(nxt, c), "b_valid": store.valid(nxt, c),
            "xy": xy, "matched": matched,
        }
        window = self._origin(images["a_valid"])
        out = {k: self.cut(v, window) for k, v in images.items()}
        match, inside = window_matches(out["xy"], out["matched"], window, images["a"].shape[1])
        rec = store.recording(ref.recording)
        sample = {"source": rec.source, "index": ref.index, "recording": rec.id}
        for key, suffix in (("a", ""), ("b", "_next")):
            hr = torch.from_numpy(np.array(out[key]))[None]  # (1, H, W), an own copy
            hr_mask = torch.from_numpy(np.array(out[f"{key}_valid"]))[None]
            lr, lr_mask = degrade(hr, hr_mask, self.scale, self.degradation)
            sample |= {f"lr{suffix}": self.norm(lr, lr_mask), f"hr{suffix}": self.norm(hr, hr_mask),
                       f"lr_mask{suffix}": lr_mask, f"hr_mask{suffix}": hr_mask}
        return sample | {"match_xy": match, "match_valid": inside}

    def _origin(self, mask: np.ndarray) -> tuple[int, int, bool]:
        """(row0, col0, flip) of this sample's window (full scans start at the origin); the
        flip is drawn before the crop here, after it in :meth:`ScanCrops.draw_window`."""
        flip = self.flip and bool(torch.rand(()) < 0.5)
        if self.crop is None:
            return 0, 0, flip
        for _ in range(CROP_TRIES):
            row0, col0 = random_crop_origin(mask.shape, self.crop)
            if crop_wrapped(mask, row0, col0, self.crop).mean() >= self.min_crop_valid:
                break
        return row0, col0, flip


__all__ = ["FramePairs", "PairMatches", "consecutive", "next_scan_matches", "posed_pairs",
           "recording_poses", "window_matches"]
