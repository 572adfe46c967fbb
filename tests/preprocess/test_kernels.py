"""The compiled preprocessing gives numpy's bits: each path against the formula it replaced, on
real BALM frames (native, 2x nearest, 2x bicubic) and on images built to hit the edge cases."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from lidarenh.preprocess import kernels, paper
from lidarenh.preprocess.paper import (
    preprocess_range,
    preprocess_signal,
    to_uint8,
    valid_percentile,
)
from tests.conftest import shared_path

BALM = "real/balm-os0-64-70scans"
PERCENTILES = (99.0, 99, 50.0, 0, 100.0, 0.5, 99.9, 37.25)


def old_to_uint8(image, valid=None, percentile=99.0):
    """to_uint8 before the compiled path (commit fc12715): its numpy expressions are kept as
    paper._to_uint8_numpy, the reference the compiled path must reproduce bit for bit."""
    if image.dtype == np.uint8:
        return image.copy()
    values = np.asarray(image, dtype=np.float32)
    return paper._to_uint8_numpy(values, values > 0 if valid is None else valid, percentile)


def old_gamma(image, gamma=1.5):
    lut = np.rint(255.0 * (np.arange(256) / 255.0) ** (1.0 / gamma)).astype(np.uint8)
    return lut[image]


def old_preprocess_signal(signal, valid=None, p_thresh=240, gamma=1.5):
    """preprocess_signal before the compiled path, with the old to_uint8 and gamma."""
    valid = np.asarray(signal) > 0 if valid is None else valid
    image = old_to_uint8(signal, valid)
    h, w = image.shape
    grid = (max(1, -(-w // 32)), max(1, -(-h // 32)))
    dark = old_gamma(cv2.createCLAHE(clipLimit=2.0, tileGridSize=grid).apply(image), gamma)
    out = np.where(image >= p_thresh, image, dark)
    out[~valid] = 0
    return out


@pytest.fixture(scope="module")
def balm_images():
    """(name, image float32, valid bool) of three BALM scans (64 x 2048): signal, near-IR and
    range, and each signal's 2x nearest and 2x bicubic upsampling (the SR output's size)."""
    from lidarenh.io.sources import open_recording

    rec = open_recording(shared_path(BALM))
    out = []
    for i in (0, 31, 69):
        frame = rec[i]
        out += [(f"{i} signal", frame.signal, frame.valid), (f"{i} range", frame.range, None)]
        if frame.near_ir is not None:
            out.append((f"{i} near_ir", frame.near_ir, frame.valid))
        valid2 = np.repeat(np.repeat(frame.valid, 2, 0), 2, 1)
        nearest = np.repeat(np.repeat(frame.signal, 2, 0), 2, 1)
        h, w = frame.signal.shape
        bicubic = cv2.resize(frame.signal, (2 * w, 2 * h), interpolation=cv2.INTER_CUBIC)
        # bicubic rings below 0: the raw one takes numpy's path, the clamped one the compiled
        out += [(f"{i} nearest", nearest, valid2), (f"{i} bicubic", bicubic, valid2),
                (f"{i} bicubic>=0", np.maximum(bicubic, 0) * valid2, valid2)]
    return out


def edge_images():
    """(name, image, valid) built for the corner cases: ties, zeros, nothing or one pixel
    valid, negative / NaN / inf values, uint8 and integer input, a mask that is not bool."""
    rng = np.random.default_rng(15)
    ties = rng.integers(0, 4, (37, 53)).astype(np.float32)
    one = np.zeros((8, 16), np.float32)
    one[3, 5] = 7.25
    weird = rng.random((9, 11)).astype(np.float32) * 50
    weird[0, :3] = (-1.0, np.nan, np.inf)
    tiny = np.full((4, 4), 1e-45, np.float32)  # a subnormal scale: 255 / scale overflows
    return [
        ("random", rng.random((64, 128)).astype(np.float32) * 1e4, None),
        ("random masked", rng.random((64, 128)).astype(np.float32), rng.random((64, 128)) > .5),
        ("ties", ties, None), ("ties masked", ties, rng.random(ties.shape) > 0.3),
        ("zeros", np.zeros((16, 32), np.float32), None),
        ("all invalid", ties, np.zeros(ties.shape, bool)),
        ("zeros valid", np.zeros((16, 32), np.float32), np.ones((16, 32), bool)),
        ("one valid", one, None), ("one valid in mask", one, one > 0),
        ("negative nan inf", weird, np.ones(weird.shape, bool)), ("nan unmasked", weird, None),
        ("minus zero", np.full((4, 6), -0.0, np.float32), np.ones((4, 6), bool)),
        ("subnormal", tiny, None),
        ("uint8", rng.integers(0, 256, (32, 64)).astype(np.uint8), None),
        ("uint16", rng.integers(0, 4000, (32, 64)).astype(np.uint16), None),
        ("float64", rng.random((32, 64)) * 300, None),
        ("int mask", ties, (ties > 1).astype(np.uint8)),
        ("strided", rng.random((64, 256)).astype(np.float32)[:, ::2], None),
    ]


def test_valid_percentile_equals_numpy(balm_images):
    rng = np.random.default_rng(0)
    cases = [(name, x, x > 0 if v is None else v) for name, x, v in balm_images]
    for n in (1, 2, 3, 5, 100, 101, 1000):  # interpolation weights at and around 0.5
        x = rng.integers(0, 20, n).astype(np.float32) * np.float32(0.1)
        cases.append((f"n={n}", x.reshape(1, n), np.ones((1, n), bool)))
    for name, x, v in cases:
        x, v = np.ascontiguousarray(x, np.float32), np.ascontiguousarray(v)
        if not (x[v] >= 0).all() or np.signbit(x[v]).any():
            assert valid_percentile(x, v, 99.0) is None, name
            continue
        for q in PERCENTILES:
            found = valid_percentile(x, v, q)
            assert found == (float(np.percentile(x[v], q)), float(x[v].max())), (name, q)


def test_select_pair_is_the_sorted_order(balm_images):
    """Both selects, on real images and on one whose strided sample misses the ranks (the
    sampled pixels hold the smallest value): the sample's bracket and the radix fallback."""
    step = (128 * 4096 // kernels.SAMPLE) | 1
    tricky = np.full(128 * 4096, 5.0, np.float32)
    tricky[::step] = 1.0
    tricky[7::11] = np.arange(tricky[7::11].size, dtype=np.float32)
    cases = [(x, x > 0 if v is None else v) for _, x, v in balm_images[:6]]
    cases.append((tricky.reshape(128, 4096), np.ones((128, 4096), bool)))
    for image, valid in cases:
        bits = np.ascontiguousarray(image, np.float32).ravel().view(np.uint32)
        valid = np.ascontiguousarray(valid).ravel()
        if (bits[valid] >= kernels.NOT_FINITE).any():
            continue  # negative values: both decline (test_valid_percentile_declines_...)
        truth, n = np.sort(bits[valid]), int(valid.sum())
        for k in sorted({0, 1, n // 2, (99 * (n - 1)) // 100, n - 2, n - 1} - {-1}):
            expected = (True, truth[k], truth[min(k + 1, n - 1)], truth[-1], n)
            assert kernels.select_pair(bits, valid, k, n) == expected, k
            assert kernels.order_statistics(bits, valid, k) == expected, k


def test_valid_percentile_declines_what_numpy_must_decide():
    x = np.array([[1.0, 2.0, -3.0]], np.float32)
    ok = np.array([[True, True, False]])
    assert valid_percentile(x, ok, 99.0) is not None
    assert valid_percentile(x, np.ones_like(ok), 99.0) is None  # a negative value
    assert valid_percentile(np.array([[1.0, np.nan]], np.float32), np.ones((1, 2), bool), 50) \
        is None
    assert valid_percentile(x, ok, np.float64(99.0)) is None  # numpy then interpolates in f64


def outcome(function, *args, **kwargs):
    """The function's result, or the type of what it raised."""
    try:
        return function(*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - the old code's failure is part of its behaviour
        return type(exc)


def test_to_uint8_and_preprocessing_equal_the_numpy_formulas(balm_images):
    # the corner cases (NaN, inf, a subnormal scale) overflow the numpy formulas on purpose:
    # both paths must give the same bytes for them
    with np.errstate(over="ignore", invalid="ignore"):
        for name, image, valid in balm_images + edge_images():
            for q in (99.0, 50, 100.0):
                expected = outcome(old_to_uint8, image, valid, percentile=q)
                found = outcome(to_uint8, image, valid, percentile=q)
                assert found is expected if isinstance(expected, type) else np.array_equal(
                    found, expected), (name, q)
            if valid is None or valid.dtype == bool:
                sig = preprocess_signal(image, valid)
                assert sig.dtype == np.uint8 and np.array_equal(
                    sig, old_preprocess_signal(image, valid)), name
            assert np.array_equal(preprocess_range(image), old_gamma(old_to_uint8(image))), name
    lit = preprocess_signal(balm_images[0][1], balm_images[0][2])
    assert 0 < (lit > 0).mean() <= balm_images[0][2].mean()  # not all black, black where empty


def test_scale_to_uint8_rounds_like_numpy_at_halves():
    halves = np.arange(256, dtype=np.float32) + np.float32(0.5)
    x = np.concatenate([np.nextafter(halves, -np.inf), halves, np.nextafter(halves, np.inf),
                        np.float32([0, 1e-30, 254.99998, 255, 255.5, 256, 1e30, np.inf])])
    valid = np.ones(x.size, bool)
    valid[::7] = False
    for factor in (np.float32(1.0), np.float32(255 / 97.3), np.float32(0.5)):
        out = np.clip(x * factor, 0.0, 255.0)
        out[~valid] = 0
        assert np.array_equal(kernels.scale_to_uint8(x, valid, factor),
                              np.rint(out).astype(np.uint8)), factor


def test_keep_or_lut_is_the_bright_dark_choice():
    rng = np.random.default_rng(4)
    image, other = (rng.integers(0, 256, 5000).astype(np.uint8) for _ in range(2))
    lut = rng.integers(0, 256, 256).astype(np.uint8)
    valid = rng.random(5000) > 0.2
    for threshold in (240, 0, 255, 256, 1):
        expected = np.where(image >= threshold, image, lut[other])
        expected[~valid] = 0
        assert np.array_equal(kernels.keep_or_lut(image, other, lut, valid, threshold),
                              expected), threshold
    signal = np.float32(rng.random((40, 64)) * 100)
    for p_thresh in (240, 239.5, 0, -3.5, 255, 255.5, 300, np.float64(17.2), np.nan, np.inf):
        assert np.array_equal(preprocess_signal(signal, p_thresh=p_thresh),
                              old_preprocess_signal(signal, p_thresh=p_thresh)), p_thresh
