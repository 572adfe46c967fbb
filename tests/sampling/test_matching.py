"""MNN matching: symmetric, recovers a permutation, matches colour planes separately."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lidarenh.sampling.matching import match_features, mnn_match


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 40), st.integers(0, 40), st.integers(0, 2**31 - 1), st.booleans())
def test_mnn_is_symmetric(na, nb, seed, binary):
    rng = np.random.default_rng(seed)
    if binary:
        a = rng.integers(0, 256, (na, 32), dtype=np.uint8)
        b = rng.integers(0, 256, (nb, 32), dtype=np.uint8)
    else:
        a = rng.normal(size=(na, 16)).astype(np.float32)
        b = rng.normal(size=(nb, 16)).astype(np.float32)
    ab = mnn_match(a, b)
    ba = mnn_match(b, a)
    assert {tuple(p) for p in ab} == {(j, i) for i, j in ba}
    # one-to-one
    assert len(set(ab[:, 0])) == len(ab) and len(set(ab[:, 1])) == len(ab)


def test_mnn_recovers_a_noisy_permutation():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(200, 128)).astype(np.float32)
    perm = rng.permutation(200)
    b = a[perm] + rng.normal(scale=0.05, size=a.shape).astype(np.float32)
    pairs = mnn_match(a, b)
    assert len(pairs) == 200
    assert np.array_equal(perm[pairs[:, 1]], pairs[:, 0])


def test_hamming_distance_matches_bit_count():
    a = np.array([[0b1111_0000]], np.uint8)
    b = np.array([[0b0000_0000], [0b1111_0001]], np.uint8)
    from lidarenh.sampling.matching import descriptor_distances

    np.testing.assert_array_equal(descriptor_distances(a, b), [[4.0, 1.0]])


def test_colour_planes_are_matched_plane_by_plane():
    rng = np.random.default_rng(2)
    d = rng.normal(size=(10, 8)).astype(np.float32)
    prev = {"descriptors": np.concatenate([d, d]), "plane": np.repeat([0, 1], 10)}
    cur = {"descriptors": np.concatenate([d, d]), "plane": np.repeat([0, 1], 10)}
    pairs = match_features(prev, cur)
    assert len(pairs) == 20
    assert np.array_equal(prev["plane"][pairs[:, 0]], cur["plane"][pairs[:, 1]])
