"""The paper's image preprocessing (Ha et al., Algorithm 1, lines 6-13): gamma and CLAHE.

Lidar images look dark, so the paper brightens them before any enhancement or keypoint
detection:

- range images: a gamma transform;
- signal images: pixels at or above ``p_thresh = 240`` are kept as they are; the others are
  replaced by a contrast-limited adaptive histogram equalisation (CLAHE) of the image and then
  gamma-transformed.

The paper works on 8-bit images and does not give the gamma value, the CLAHE clip limit or
its tile size; the defaults below (gamma 1.5, clip 2.0, 32 x 32 pixel tiles) are ours and are
arguments. Sensor images are float32 in sensor units (see LidarFrame), so
:func:`to_uint8` first maps them to 0..255 with a robust per-image scale (the 99th
percentile of the valid pixels becomes 255), which is what a driver's 8-bit export does.

All functions take numpy arrays and return new arrays; none modifies its input.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from lidarenh.preprocess import kernels

P_THRESH = 240  # the paper's threshold on 8-bit signal values
DEFAULT_GAMMA = 1.5  # not in the paper; > 1 brightens: out = 255 * (x / 255) ** (1 / gamma)
DEFAULT_CLIP_LIMIT = 2.0  # OpenCV's CLAHE clip limit (not given in the paper)
DEFAULT_TILE_PX = 32  # CLAHE tile edge in pixels; 128 x 1024 -> a 4 x 32 tile grid


def _check_image(image: np.ndarray, name: str) -> None:
    if not isinstance(image, np.ndarray) or image.ndim != 2:
        shape = getattr(image, "shape", type(image).__name__)
        raise ValueError(f"{name}: expected a 2-D (H, W) array, found {shape}")


def to_uint8(
    image: np.ndarray, valid: np.ndarray | None = None, *, percentile: float = 99.0
) -> np.ndarray:
    """Map a float image in sensor units to uint8 0..255 with a robust per-image scale.

    Args:
        image: (H, W) float or integer array, non-negative sensor units (or metres for range).
        valid: (H, W) bool, pixels to use for the scale and to keep; others become 0.
            Default: pixels with image > 0.
        percentile: the percentile of the valid pixels that maps to 255 (higher values clip).

    Returns:
        (H, W) uint8. An image without valid pixels maps to all zeros.
    """
    _check_image(image, "to_uint8")
    if image.dtype == np.uint8:
        return image.copy()
    values = np.ascontiguousarray(image, dtype=np.float32)
    valid = values > 0 if valid is None else valid
    fast = _to_uint8_compiled(values, valid, percentile)
    return fast if fast is not None else _to_uint8_numpy(values, valid, percentile)


def _to_uint8_numpy(values: np.ndarray, valid: np.ndarray, percentile: float) -> np.ndarray:
    """to_uint8 as numpy expressions: the reference the compiled path reproduces, and the path
    for what that one does not take (negative, infinite or NaN valid values, a non-bool mask)."""
    if not valid.any():
        return np.zeros(values.shape, np.uint8)
    scale = float(np.percentile(values[valid], percentile))
    scale = scale if scale > 0 else float(values[valid].max()) or 1.0
    out = np.clip(values * (255.0 / scale), 0.0, 255.0)
    out[~valid] = 0.0
    return np.rint(out).astype(np.uint8)


def _to_uint8_compiled(values: np.ndarray, valid, percentile) -> np.ndarray | None:
    """to_uint8 of C-contiguous float32 `values` in two compiled passes for the scale and one
    for the pixels, bit-identical to :func:`_to_uint8_numpy`; None where it does not apply."""
    if not _bool_mask(valid, values.shape):
        return None
    valid = np.ascontiguousarray(valid)
    if not valid.any():
        return np.zeros(values.shape, np.uint8)
    found = valid_percentile(values, valid, percentile)
    if found is None:
        return None
    scale, largest = found
    scale = scale if scale > 0 else largest or 1.0
    with np.errstate(over="ignore"):  # numpy's own path below warns, once, as it did
        factor = np.float32(255.0 / scale)  # numpy casts the Python float so in values * f
    if not np.isfinite(factor):  # a subnormal scale: numpy's 0 * inf = NaN case, left to it
        return None
    return kernels.scale_to_uint8(values.ravel(), valid.ravel(), factor).reshape(values.shape)


def _bool_mask(valid, shape: tuple) -> bool:
    """`valid` is a bool array of `shape`: what the compiled paths take (else numpy's)."""
    return isinstance(valid, np.ndarray) and valid.dtype == bool and valid.shape == shape


def valid_percentile(
    values: np.ndarray, valid: np.ndarray, percentile: float
) -> tuple[float, float] | None:
    """``(np.percentile(values[valid], percentile), values[valid].max())`` bit for bit
    (numpy's default linear method, float32 interpolation as numpy does for a Python-number
    percentile), by a compiled select (kernels.select_pair) instead of a copy and a partition.

    Args:
        values: (H, W) C-contiguous float32.
        valid: (H, W) C-contiguous bool with at least one True.
        percentile: a Python int or float in [0, 100].

    Returns:
        (percentile, largest) as Python floats, or None where numpy must decide: a valid value
        that is negative (-0.0 included), infinite or NaN, or a percentile of another type.
    """
    if type(percentile) not in (int, float) or not 0 <= percentile <= 100:
        return None
    n = int(np.count_nonzero(valid))
    index = (n - 1) * (percentile / 100)  # numpy's virtual index, in float64
    below = int(np.floor(index))
    ok, low, high, top, _ = kernels.select_pair(
        values.ravel().view(np.uint32), valid.ravel(), min(below, n - 1), n)
    if not ok:
        return None
    a, b, largest = (np.uint32(x).view(np.float32) for x in (low, high, top))
    if index >= n - 1:  # numpy takes the last order statistic
        return float(largest), float(largest)
    t = index - below
    diff = b - a  # numpy's _lerp, in float32 (the Python-float weight is cast to float32)
    value = b - diff * np.float32(1 - t) if t >= 0.5 else a + diff * np.float32(t)
    return float(value), float(largest)


def gamma_correct(image: np.ndarray, gamma: float = DEFAULT_GAMMA) -> np.ndarray:
    """Gamma transform of an 8-bit image: ``255 * (x / 255) ** (1 / gamma)``.

    Args:
        image: (H, W) uint8.
        gamma: > 0; values above 1 brighten dark pixels (the paper's purpose), 1 is identity.

    Returns:
        (H, W) uint8; 0 stays 0 and 255 stays 255.
    """
    _check_image(image, "gamma_correct")
    if image.dtype != np.uint8:
        raise ValueError(f"gamma_correct: expected a uint8 image, found {image.dtype}")
    # cv2.LUT gives lut[image] ~10x faster than numpy's fancy indexing
    return cv2.LUT(image, gamma_table(gamma))


def gamma_table(gamma: float) -> np.ndarray:
    """(256,) uint8 ``rint(255 (x / 255) ** (1 / gamma))`` of every 8-bit x: the gamma
    transform as a lookup table (exact for 8-bit data, ~10x faster than a per-pixel power)."""
    if not gamma > 0:
        raise ValueError(f"gamma_correct: expected gamma > 0, found {gamma}")
    return np.rint(255.0 * (np.arange(256) / 255.0) ** (1.0 / gamma)).astype(np.uint8)


def clahe(
    image: np.ndarray, *, clip_limit: float = DEFAULT_CLIP_LIMIT, tile_px: int = DEFAULT_TILE_PX
) -> np.ndarray:
    """OpenCV CLAHE on an 8-bit image with square tiles of about `tile_px` pixels.

    Args:
        image: (H, W) uint8.
        clip_limit: contrast limit of each tile's histogram.
        tile_px: tile edge in pixels; the grid is (ceil(W / tile_px), ceil(H / tile_px)) so
            lidar images (wide, short) get square tiles rather than OpenCV's fixed 8 x 8 grid.

    Returns:
        (H, W) uint8.
    """
    _check_image(image, "clahe")
    h, w = image.shape
    grid = (max(1, -(-w // tile_px)), max(1, -(-h // tile_px)))  # OpenCV wants (x, y)
    return cv2.createCLAHE(clipLimit=float(clip_limit), tileGridSize=grid).apply(image)


def preprocess_range(
    range_m: np.ndarray, *, gamma: float = DEFAULT_GAMMA, percentile: float = 99.0
) -> np.ndarray:
    """The paper's range preprocessing: 8-bit scaling, then gamma.

    Args:
        range_m: (H, W) float32 metres, 0 = no return.

    Returns:
        (H, W) uint8, 0 where there is no return.
    """
    return gamma_correct(to_uint8(range_m, percentile=percentile), gamma)


def preprocess_signal(
    signal: np.ndarray,
    valid: np.ndarray | None = None,
    *,
    p_thresh: int = P_THRESH,
    gamma: float = DEFAULT_GAMMA,
    clip_limit: float = DEFAULT_CLIP_LIMIT,
    tile_px: int = DEFAULT_TILE_PX,
    percentile: float = 99.0,
) -> np.ndarray:
    """The paper's signal preprocessing: keep pixels >= p_thresh, CLAHE + gamma the rest.

    Also used for near-IR and reflectivity images (any intensity-like channel).

    Args:
        signal: (H, W) float32 sensor units, or uint8 already on the 0..255 scale.
        valid: (H, W) bool; invalid pixels are 0 in the output. Default: signal > 0.
        p_thresh: 8-bit threshold; pixels at or above it are retained unchanged.

    Returns:
        (H, W) uint8.
    """
    valid = np.asarray(signal) > 0 if valid is None else valid
    image = to_uint8(signal, valid, percentile=percentile)
    equalized = clahe(image, clip_limit=clip_limit, tile_px=tile_px)
    if _bool_mask(valid, image.shape) and np.isfinite(p_thresh):
        # one compiled pass for gamma, the bright/dark choice and the mask below; on 8-bit
        # values x >= p_thresh is x >= ceil(p_thresh)
        threshold = min(max(math.ceil(p_thresh), 0), 256)
        out = kernels.keep_or_lut(image.ravel(), equalized.ravel(), gamma_table(gamma),
                                  np.ascontiguousarray(valid).ravel(), threshold)
        return out.reshape(image.shape)
    out = np.where(image >= p_thresh, image, gamma_correct(equalized, gamma))
    # CLAHE lifts empty pixels too; a pixel without a return must stay black.
    out[~valid] = 0
    return out


def paper_preprocess(image: np.ndarray, kind: str, **options) -> np.ndarray:
    """Dispatch on the channel kind: ``"range"`` -> gamma; anything else -> CLAHE + gamma.

    Args:
        image: (H, W) float32 in the channel's units.
        kind: "range", "signal", "near_ir" or "reflectivity".
        options: keyword arguments of :func:`preprocess_range` / :func:`preprocess_signal`.

    Returns:
        (H, W) uint8.
    """
    if kind == "range":
        return preprocess_range(image, **options)
    if kind in ("signal", "near_ir", "reflectivity"):
        return preprocess_signal(image, **options)
    raise ValueError(
        f"paper_preprocess: expected kind range, signal, near_ir or reflectivity, found {kind!r}"
    )
