"""The compiled matching loops give numpy's results: Hamming distances the unpacked-bits
formula's float32 on ORB descriptors of real BALM scans and on random ones of other lengths,
argmins numpy's first minimum (ties, NaN); matches on real frames are unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.preprocess.paper import preprocess_signal
from lidarenh.sampling.match_kernels import hamming_distances, row_and_column_argmins
from lidarenh.sampling.matching import descriptor_distances, match_features, mutual_best
from tests.conftest import shared_path


def unpacked_distances(a, b):
    """descriptor_distances' uint8 branch before the compiled kernel (commit fc12715)."""
    bits_a = np.unpackbits(a, axis=1).astype(np.float32)
    bits_b = np.unpackbits(b, axis=1).astype(np.float32)
    return bits_a.sum(1)[:, None] + bits_b.sum(1)[None, :] - 2.0 * bits_a @ bits_b.T


@pytest.fixture(scope="module")
def balm_features():
    """ORB keypoint dicts of the paper's sig image of four consecutive BALM scans."""
    from lidarenh.io.sources import open_recording
    from lidarenh.sampling.keypoints import make_detector

    rec = open_recording(shared_path("real/balm-os0-64-70scans"))
    detector = make_detector("orb", max_keypoints=500)
    return [detector({"image": preprocess_signal(rec[i].signal, rec[i].valid)})
            for i in range(10, 14)]


def test_hamming_equals_unpacked_bits_on_real_orb_descriptors(balm_features):
    for prev, cur in zip(balm_features[:-1], balm_features[1:], strict=True):
        a, b = prev["descriptors"], cur["descriptors"]
        assert a.dtype == np.uint8 and a.shape[1] == 32 and len(a) > 100
        expected = unpacked_distances(a, b)
        found = descriptor_distances(a, b)
        assert found.dtype == np.float32 and np.array_equal(found, expected)
        assert np.array_equal(mutual_best(found), mutual_best(expected))  # ties kept
        assert (np.diag(descriptor_distances(a, a)) == 0).all()
        # a non-contiguous selection, as match_features makes per plane
        assert np.array_equal(descriptor_distances(a[::3], b[1::2]),
                              unpacked_distances(a[::3], b[1::2]))


def test_hamming_equals_unpacked_bits_for_any_length():
    rng = np.random.default_rng(7)
    for na, nb, d in ((0, 5, 32), (5, 0, 32), (1, 1, 1), (17, 9, 5), (40, 33, 61), (8, 8, 64)):
        a = rng.integers(0, 256, (na, d), dtype=np.uint8)
        b = rng.integers(0, 256, (nb, d), dtype=np.uint8)
        pairs = min(na, nb) > 1
        if pairs:
            b[0] = a[0]  # a zero distance
            b[-1] = ~a[-1]  # every bit differs
        found = hamming_distances(a, b)
        assert found.shape == (na, nb) and np.array_equal(found, unpacked_distances(a, b))
        if pairs:
            assert found[0, 0] == 0 and found[-1, -1] == 8 * d


def test_matches_of_real_frames_are_the_unpacked_formulas(balm_features, monkeypatch):
    import lidarenh.sampling.matching as matching

    pairs = list(zip(balm_features[:-1], balm_features[1:], strict=True))
    found = [match_features(prev, cur) for prev, cur in pairs]
    monkeypatch.setattr(matching, "hamming_distances", unpacked_distances)
    expected = [match_features(prev, cur) for prev, cur in pairs]
    for f, e in zip(found, expected, strict=True):
        assert len(f) > 50 and np.array_equal(f, e)


def test_argmins_are_numpys_first_minimum(balm_features):
    rng = np.random.default_rng(11)
    costs = [descriptor_distances(p["descriptors"], c["descriptors"])  # integer ties
             for p, c in zip(balm_features[:-1], balm_features[1:], strict=True)]
    costs += [rng.integers(0, 3, (n, m)).astype(np.float32) for n, m in ((1, 1), (1, 9),
                                                                         (9, 1), (30, 40))]
    costs += [np.zeros((5, 4), np.float32), rng.normal(size=(20, 7)),
              -np.abs(rng.normal(size=(6, 6))).astype(np.float32) * 0.0]  # -0.0 and 0.0 tie
    with_nan = rng.normal(size=(12, 10)).astype(np.float32)
    with_nan[3, 4] = with_nan[7, 1] = np.nan
    for cost in costs + [with_nan, with_nan.T, costs[0][::2, 1::3]]:
        rows, cols = row_and_column_argmins(cost)
        assert np.array_equal(rows, np.argmin(cost, axis=1)), cost.shape
        assert np.array_equal(cols, np.argmin(cost, axis=0)), cost.shape
    with pytest.raises(ValueError):
        row_and_column_argmins(np.zeros((0, 3), np.float32))
