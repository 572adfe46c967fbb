"""3-pixel keypoint repeatability between two lidar frames, by reprojection with range and pose.

A keypoint of frame A is lifted to 3D with A's range (the xyz of its native pixel), moved into
frame B with the ground-truth relative pose, and projected into B's image with B's sensor
geometry. It counts as *visible* in B when B has a return at that pixel whose range agrees with
the predicted range (within ``max(abs_tol_m, rel_tol * range)``): otherwise it is occluded, out of
the field of view, or fell on a surface B did not see, and it is left out of the score. A visible
keypoint is *repeated* when B has a keypoint within `threshold_px` native pixels, column distance
measured around the 360-degree wrap. With ``symmetric=True`` the same is done from B into A and
the score is (repeated A + repeated B) / (visible A + visible B).

Keypoints of super-resolved images are first mapped to native pixel coordinates
(``(x + 0.5) / s - 0.5``), so the 3 px threshold is in native pixels for every image kind.
Motion within a scan is ignored (each frame is treated as taken at one instant).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lidarenh.data.correspondence import ABS_TOL_M, REL_TOL, land_in
from lidarenh.io.frame import LidarFrame


@dataclass
class Repeatability:
    """Result of one frame pair."""

    score: float  # repeated / visible, nan when nothing was visible
    repeated: int
    visible: int


def to_native(
    keypoints: np.ndarray, image_shape: tuple[int, ...], frame_shape: tuple[int, int]
) -> np.ndarray:
    """(N, 2) x/y keypoints of an image of `image_shape` -> (N, 2) float64 native x/y."""
    sx = image_shape[1] / frame_shape[1]
    sy = image_shape[0] / frame_shape[0]
    kp = np.asarray(keypoints, np.float64).reshape(-1, 2)
    return np.stack([(kp[:, 0] + 0.5) / sx - 0.5, (kp[:, 1] + 0.5) / sy - 0.5], axis=1)


def reproject(
    keypoints: np.ndarray,
    frame_a: LidarFrame,
    frame_b: LidarFrame,
    a_to_b: np.ndarray,
    abs_tol_m: float = ABS_TOL_M,
    rel_tol: float = REL_TOL,
) -> tuple[np.ndarray, np.ndarray]:
    """Move native x/y keypoints of frame A into frame B.

    Args:
        keypoints: (N, 2) native x (column) / y (row) in A.
        a_to_b: (4, 4) pose of B in A's frame (``Trajectory.relative(a, b)``), metres.

    Returns:
        (N, 2) float64 x/y in B, and (N,) bool: visible in B (A had a return, B has a return of
        the predicted range there).
    """
    h, w = frame_a.shape
    kp = np.asarray(keypoints, np.float64).reshape(-1, 2)
    ra = np.clip(np.rint(kp[:, 1]).astype(np.int64), 0, h - 1)
    ca = np.rint(kp[:, 0]).astype(np.int64) % w
    has_a = frame_a.range[ra, ca] > 0
    p_a = frame_a.xyz[ra, ca].astype(np.float64)  # (N, 3) in A
    cols, rows, seen = land_in(p_a, a_to_b, frame_b.range, frame_b.geometry, abs_tol_m, rel_tol)
    return np.stack([cols, rows.astype(np.float64)], axis=1), has_a & seen


def _repeated(
    projected: np.ndarray, keypoints: np.ndarray, width: int, threshold_px: float
) -> np.ndarray:
    """(N,) bool: a keypoint of `keypoints` (M, 2) lies within threshold of each projected point."""
    if len(projected) == 0 or len(keypoints) == 0:
        return np.zeros(len(projected), bool)
    dx = np.abs(projected[:, None, 0] - keypoints[None, :, 0]) % width
    dx = np.minimum(dx, width - dx)  # wrap-around in azimuth
    dy = projected[:, None, 1] - keypoints[None, :, 1]
    return ((dx * dx + dy * dy) <= threshold_px**2).any(axis=1)


def repeatability(
    kp_a: np.ndarray,
    kp_b: np.ndarray,
    frame_a: LidarFrame,
    frame_b: LidarFrame,
    a_to_b: np.ndarray,
    threshold_px: float = 3.0,
    symmetric: bool = True,
) -> Repeatability:
    """Repeatability of native x/y keypoints `kp_a` (N, 2) and `kp_b` (M, 2) of two frames.

    Args:
        a_to_b: (4, 4) ground-truth pose of frame B in frame A's sensor frame.
        threshold_px: match radius in native pixels.
        symmetric: also score B's keypoints in A (the usual definition); else A -> B only.
    """
    proj, vis = reproject(kp_a, frame_a, frame_b, a_to_b)
    rep = _repeated(
        proj[vis], np.asarray(kp_b, float).reshape(-1, 2), frame_b.shape[1], threshold_px
    )
    repeated, visible = int(rep.sum()), int(vis.sum())
    if symmetric:
        proj, vis = reproject(kp_b, frame_b, frame_a, np.linalg.inv(a_to_b))
        rep = _repeated(
            proj[vis], np.asarray(kp_a, float).reshape(-1, 2), frame_a.shape[1], threshold_px
        )
        repeated, visible = repeated + int(rep.sum()), visible + int(vis.sum())
    return Repeatability(repeated / visible if visible else float("nan"), repeated, visible)


def sequence_repeatability(
    frames,
    poses: np.ndarray,
    images_of,
    detector,
    threshold_px: float = 3.0,
    keep_on_returns: bool = True,
) -> dict[str, float]:
    """Mean repeatability of `detector` on each image kind over consecutive frame pairs.

    Args:
        frames: LidarFrames in order.
        poses: (N, 4, 4) ground-truth poses of those frames (world <- sensor).
        images_of: frame -> {image kind: image} (e.g. an Enhancer with its kinds bound).
        detector: dict-in/dict-out detector (lidarenh.sampling.keypoints).
        keep_on_returns: drop keypoints whose native pixel has no return (as the sampler does).

    Returns:
        image kind -> mean score over pairs (pairs with nothing visible are skipped).
    """
    scores: dict[str, list[float]] = {}
    before: tuple[LidarFrame, dict] | None = None
    for i, frame in enumerate(frames):
        native = {}
        for kind, image in images_of(frame).items():
            kp = to_native(detector({"image": image})["keypoints"], image.shape[:2], frame.shape)
            if keep_on_returns and len(kp):
                r = np.clip(np.rint(kp[:, 1]).astype(np.int64), 0, frame.shape[0] - 1)
                c = np.rint(kp[:, 0]).astype(np.int64) % frame.shape[1]
                kp = kp[frame.valid[r, c]]
            native[kind] = kp
        if before is not None:
            frame_a, kps_a = before
            a_to_b = np.linalg.inv(poses[i - 1]) @ poses[i]
            for kind, kp in native.items():
                if kind in kps_a:
                    res = repeatability(kps_a[kind], kp, frame_a, frame, a_to_b, threshold_px)
                    if res.visible:
                        scores.setdefault(kind, []).append(res.score)
        before = (frame, native)
    return {kind: float(np.mean(v)) for kind, v in scores.items()}
