"""Keypoint detectors on lidar images behind one dict-in/dict-out contract.

Every detector is called as ``detector({"image": image})`` and returns

* ``keypoints``: (N, 2) float32 pixel coordinates, ``x`` = column, ``y`` = row (pixel centres
  at integers, the OpenCV / kornia convention);
* ``scores``: (N,) float32 detector response (larger is stronger);
* ``descriptors``: (N, D) uint8 (binary, ORB: compare with Hamming) or float32 (compare with L2);
* ``plane``: (N,) int64 which image plane the keypoint was found on (0 for grey images; 0, 1, 2
  = R, G, B for colour images, which are detected plane by plane as in the paper).

Input images are (H, W) grey or (H, W, 3) colour, of any dtype. OpenCV's ORB/SIFT/FAST/GFTT
need 8-bit input and the kornia / ALIKED nets want float in [0, 1], so every image is converted
ONCE by :func:`to_uint8` (uint8 passes through; float images in [0, 1] are scaled by 255; any
other float or 16-bit image is stretched linearly from 0 to the 99.9th percentile of its
non-zero pixels, clipped) and the float detectors divide that by 255. Doing the conversion in
one place keeps all detectors on exactly the same pixels.

Only detectors that need no download are offered: OpenCV ORB, SIFT, GFTT and FAST (those two
with SIFT descriptors), kornia DoG and Harris scale-space detectors with SIFT descriptors, and
ALIKED from a local weights file (OpenCV 5 has no AKAZE / BRISK / KAZE).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from lidarenh.errors import ConfigError, fail

DETECTORS = ("orb", "sift", "gftt", "fast", "dog", "harris", "aliked")


class Detector(Protocol):
    """What the sampler needs from a detector."""

    name: str

    def __call__(self, data: dict) -> dict: ...


def to_uint8(image: np.ndarray) -> np.ndarray:
    """Convert a grey or colour image to uint8 once, the same way for every detector.

    uint8 passes through. Float images whose values lie in [0, 1] are scaled by 255. Anything
    else (uint16 sensor units, float metres) is stretched linearly from 0 to the 99.9th
    percentile of its non-zero pixels and clipped, so a few far returns do not darken the rest.
    """
    a = np.asarray(image)
    if a.dtype == np.uint8:
        return a
    f = np.nan_to_num(a.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    if a.dtype.kind == "f" and f.min(initial=0.0) >= 0.0 and f.max(initial=0.0) <= 1.0:
        return np.round(f * 255.0).astype(np.uint8)
    positive = f[f > 0]
    top = float(np.percentile(positive, 99.9)) if positive.size else 1.0
    return np.round(np.clip(f / max(top, 1e-12), 0.0, 1.0) * 255.0).astype(np.uint8)


def planes(image: np.ndarray) -> list[np.ndarray]:
    """The 8-bit planes a detector runs on: [grey] or [R, G, B] of an (H, W, 3) image."""
    a = to_uint8(image)
    if a.ndim == 2:
        return [a]
    if a.ndim == 3 and a.shape[2] == 3:
        return [np.ascontiguousarray(a[..., k]) for k in range(3)]
    raise ConfigError(f"keypoint detection expects an (H, W) or (H, W, 3) image, found {a.shape}")


def empty_features(descriptor_size: int, dtype: type) -> dict:
    """The contract's dict with no keypoints."""
    return {
        "keypoints": np.zeros((0, 2), np.float32),
        "scores": np.zeros(0, np.float32),
        "descriptors": np.zeros((0, descriptor_size), dtype),
        "plane": np.zeros(0, np.int64),
    }


def _concat(per_plane: list[dict]) -> dict:
    """Join the per-plane results, tagging each keypoint with its plane number."""
    out = {
        k: np.concatenate([p[k] for p in per_plane]) for k in ("keypoints", "scores", "descriptors")
    }
    out["plane"] = np.concatenate(
        [np.full(len(p["keypoints"]), i, np.int64) for i, p in enumerate(per_plane)]
    )
    return out


class _PlaneDetector(ABC):
    """Base: convert once, split colour into planes, run `detect_plane`, concatenate."""

    name = "base"
    descriptor_size = 128
    descriptor_dtype: type = np.float32

    pad = 0  # border added before detection (see _padded)

    def __call__(self, data: dict) -> dict:
        results = []
        for plane in planes(data["image"]):
            found = (
                self.detect_plane(_padded(plane, self.pad))
                if self.pad
                else self.detect_plane(plane)
            )
            if found is not None and self.pad:
                found = _unpad(found, self.pad, plane.shape)
            results.append(
                found
                if found is not None
                else empty_features(self.descriptor_size, self.descriptor_dtype)
            )
        return _concat(results)

    @abstractmethod
    def detect_plane(self, plane: np.ndarray) -> dict | None:
        """The contract's dict for one (H, W) uint8 plane, or None when nothing is found."""


def _padded(plane: np.ndarray, pad: int) -> np.ndarray:
    """Pad by `pad` px: columns wrap around (the image is a 360-degree panorama), rows mirror.

    OpenCV's ORB/SIFT skip a border of ~15 px, which on a 32-row lidar image is almost all of
    it; padding lets them detect up to the real edges (keypoints in the padding are dropped).
    """
    wrapped = np.concatenate([plane[:, -pad:], plane, plane[:, :pad]], axis=1)
    return cv2.copyMakeBorder(wrapped, pad, pad, 0, 0, cv2.BORDER_REFLECT_101)


def _unpad(found: dict, pad: int, shape: tuple[int, int]) -> dict:
    """Shift keypoints back from the padded image; drop those that lie in the padding."""
    kp = found["keypoints"] - np.float32(pad)
    keep = (
        (kp[:, 0] >= -0.5)
        & (kp[:, 0] < shape[1] - 0.5)
        & (kp[:, 1] >= -0.5)
        & (kp[:, 1] < shape[0] - 0.5)
    )
    out = {k: v[keep] for k, v in found.items()}
    out["keypoints"] = kp[keep]
    return out if keep.any() else None


def _from_cv(keypoints, descriptors, size: int, dtype: type) -> dict | None:
    """OpenCV keypoints + descriptors -> the contract's dict (None when nothing was found)."""
    if descriptors is None or len(keypoints) == 0:
        return None
    return {
        "keypoints": np.array([k.pt for k in keypoints], np.float32).reshape(-1, 2),
        "scores": np.array([k.response for k in keypoints], np.float32),
        "descriptors": np.asarray(descriptors, dtype).reshape(len(keypoints), size),
    }


def check_pyramid_levels(name: str, levels: int | None) -> None:
    """ConfigError unless `levels` is None, or a whole number >= 1 for the orb detector."""
    if levels is not None and (name != "orb" or levels < 1):
        raise ConfigError(f"pyramid_levels {levels!r}: expected a whole number of at least 1, "
                          f"for the orb detector only (not {name})")


@dataclass
class OpenCVDetector(_PlaneDetector):
    """OpenCV detector: ``orb`` (binary ORB descriptors), ``sift``, or ``gftt`` / ``fast``
    (corner detectors described with SIFT descriptors at a fixed 7 px keypoint size)."""

    name: str = "orb"
    max_keypoints: int = 1000  # per plane; strongest kept
    pyramid_levels: int | None = None  # ORB's scale pyramid; None = OpenCV's 8

    def __post_init__(self) -> None:
        n = self.max_keypoints
        self.pad = 16  # ORB/SIFT borders; see _padded
        self._describer = None
        check_pyramid_levels(self.name, self.pyramid_levels)
        if self.name == "orb":
            # a smaller patch than the default 31: lidar images are only 32-128 rows tall
            self._detector = cv2.ORB_create(nfeatures=n, edgeThreshold=15, patchSize=15,
                                            nlevels=self.pyramid_levels or 8)
            self.descriptor_size, self.descriptor_dtype = 32, np.uint8
        elif self.name == "sift":
            self._detector = cv2.SIFT_create(nfeatures=n)
        elif self.name == "gftt":
            self._detector = cv2.GFTTDetector_create(maxCorners=n, qualityLevel=0.01, minDistance=3)
            self._describer = cv2.SIFT_create()
        elif self.name == "fast":
            self._detector = cv2.FastFeatureDetector_create(threshold=20)
            self._describer = cv2.SIFT_create()
        else:
            raise ConfigError(
                f"unknown OpenCV detector {self.name!r}: expected orb, sift, gftt or fast"
            )

    def detect_plane(self, plane: np.ndarray) -> dict | None:
        if self._describer is None:
            kps, desc = self._detector.detectAndCompute(plane, None)
        else:
            kps = list(self._detector.detect(plane, None))
            kps = sorted(kps, key=lambda k: -k.response)[: self.max_keypoints]
            for k in kps:
                k.size = 7.0  # corner detectors give no scale; SIFT needs one
            kps, desc = self._describer.compute(plane, kps)
        return _from_cv(kps, desc, self.descriptor_size, self.descriptor_dtype)


@dataclass
class KorniaScaleSpace(_PlaneDetector):
    """kornia scale-space detector with SIFT descriptors: ``dog`` (kornia.feature.SIFTFeature)
    or ``harris`` (ScaleSpaceDetector on CornerHarris responses + LAF SIFT descriptors)."""

    name: str = "dog"
    max_keypoints: int = 1000  # per plane

    def __post_init__(self) -> None:
        import kornia.feature as KF

        if self.name == "dog":
            self._feature = KF.SIFTFeature(num_features=self.max_keypoints, upright=True)
        elif self.name == "harris":
            detector = KF.ScaleSpaceDetector(
                self.max_keypoints, resp_module=KF.CornerHarris(0.04), ori_module=KF.PassLAF()
            )
            descriptor = KF.LAFDescriptor(KF.SIFTDescriptor(41, rootsift=True), patch_size=41)
            self._feature = KF.LocalFeature(detector, descriptor)
        else:
            raise ConfigError(f"unknown kornia detector {self.name!r}: expected dog or harris")
        self._feature.eval()

    def detect_plane(self, plane: np.ndarray) -> dict | None:
        import kornia.feature as KF
        import torch

        x = torch.from_numpy(plane.astype(np.float32) / 255.0)[None, None]  # (1, 1, H, W)
        with torch.inference_mode():
            lafs, responses, descs = self._feature(x)
        if lafs.shape[1] == 0:
            return None
        return {
            "keypoints": KF.get_laf_center(lafs)[0].numpy().astype(np.float32),  # (N, 2) x, y
            "scores": responses[0].reshape(-1).numpy().astype(np.float32),
            "descriptors": descs[0].numpy().astype(np.float32),
        }


@dataclass
class AlikedDetector(_PlaneDetector):
    """ALIKED (Zhao et al. 2023) from a LOCAL weights file, e.g. ../shared/weights/aliked-n16.pth;
    nothing is downloaded. The model name comes from the file name (aliked-n16, aliked-t16, ...)."""

    weights: str = ""
    max_keypoints: int = 1000  # per plane
    detection_threshold: float = 0.2
    name: str = "aliked"

    def __post_init__(self) -> None:
        import kornia.feature as KF
        import torch

        path = Path(self.weights)
        if not path.is_file():
            raise fail(path, "an ALIKED weights file (.pth state dict)", "no such file")
        model_name = path.stem
        if model_name not in ("aliked-t16", "aliked-n16", "aliked-n16rot", "aliked-n32"):
            model_name = "aliked-n16"
        self._net = KF.ALIKED(
            model_name,
            max_num_keypoints=self.max_keypoints,
            detection_threshold=self.detection_threshold,
        )
        try:
            self._net.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
        except (RuntimeError, ValueError, OSError) as exc:
            raise fail(
                path, f"{model_name} weights", f"a file that does not load ({type(exc).__name__})"
            ) from None
        self._net.eval()
        self.descriptor_size = 128  # every ALIKED config describes with 128 floats

    def detect_plane(self, plane: np.ndarray) -> dict | None:
        import torch

        x = torch.from_numpy(plane.astype(np.float32) / 255.0)[None, None]  # (1, 1, H, W)
        with torch.inference_mode():
            feats = self._net(x)[0]
        if feats.keypoints.shape[0] == 0:
            return None
        desc = feats.descriptors.numpy().astype(np.float32)
        self.descriptor_size = desc.shape[1]
        return {
            "keypoints": feats.keypoints.numpy().astype(np.float32),
            "scores": feats.keypoint_scores.numpy().astype(np.float32),
            "descriptors": desc,
        }


def make_detector(
    name: str,
    *,
    max_keypoints: int = 1000,
    weights: str | None = None,
    detection_threshold: float | None = None,
    pyramid_levels: int | None = None,
) -> Detector:
    """Build a detector by name (one of :data:`DETECTORS`) from plain values
    (`detection_threshold`: ALIKED's score threshold; None = its default 0.2;
    `pyramid_levels`: ORB's scale levels, None = 8, fewer = faster on one core)."""
    check_pyramid_levels(name, pyramid_levels)
    if name in ("orb", "sift", "gftt", "fast"):
        return OpenCVDetector(name=name, max_keypoints=max_keypoints,
                              pyramid_levels=pyramid_levels)
    if name in ("dog", "harris"):
        return KorniaScaleSpace(name=name, max_keypoints=max_keypoints)
    if name == "aliked":
        if not weights:
            raise ConfigError("detector 'aliked' needs weights: a local aliked-*.pth file")
        if detection_threshold is None:
            return AlikedDetector(weights=weights, max_keypoints=max_keypoints)
        return AlikedDetector(weights=weights, max_keypoints=max_keypoints,
                              detection_threshold=float(detection_threshold))
    raise ConfigError(f"unknown detector {name!r}: expected one of {', '.join(DETECTORS)}")
