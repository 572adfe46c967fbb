"""Mutual-nearest-neighbour (MNN) matching of keypoints between two frames.

The paper keeps only keypoints of frame t that are the mutual nearest neighbour, in descriptor
space, of a keypoint of the same image kind in frame t-1. Binary (uint8) descriptors are
compared with the Hamming distance, float descriptors with the Euclidean one, or, with
`min_similarity`, by cosine similarity: the mutual nearest neighbours of highest similarity,
kept when it exceeds the bound, as ALIKE(D)'s published matcher does (similarity above 0.8 in
the paper's code; ORB keeps Hamming). Colour images are matched plane by plane (R with R, ...),
since a keypoint's descriptor is only comparable with descriptors from the same plane.
"""

from __future__ import annotations

import numpy as np

from lidarenh.sampling.match_kernels import hamming_distances, row_and_column_argmins


def descriptor_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(Na, Nb) float32 distances: Hamming bits for uint8 descriptors, else Euclidean."""
    if a.dtype == np.uint8:
        return hamming_distances(a, b)  # integers: the same float32 as unpacked bits' a.b
    fa, fb = a.astype(np.float32), b.astype(np.float32)
    sq = (fa * fa).sum(1)[:, None] + (fb * fb).sum(1)[None, :] - 2.0 * fa @ fb.T
    return np.sqrt(np.maximum(sq, 0.0))


def cosine_similarities(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(Na, Nb) float32 cosine similarities in [-1, 1] of float descriptors (any norm)."""
    fa, fb = a.astype(np.float32), b.astype(np.float32)
    fa = fa / np.maximum(np.linalg.norm(fa, axis=1, keepdims=True), 1e-12)
    fb = fb / np.maximum(np.linalg.norm(fb, axis=1, keepdims=True), 1e-12)
    return fa @ fb.T


def mnn_match(
    desc_a: np.ndarray,
    desc_b: np.ndarray,
    max_distance: float | None = None,
    min_similarity: float | None = None,
) -> np.ndarray:
    """Mutual nearest neighbours between two descriptor sets.

    Args:
        desc_a: (Na, D) descriptors of frame A.
        desc_b: (Nb, D) descriptors of frame B, same dtype and D.
        max_distance: optional upper bound on the descriptor distance of a kept match.
        min_similarity: float descriptors only: match by cosine similarity instead of
            distance and keep pairs whose similarity is above this bound (e.g. 0.8).

    Returns:
        (M, 2) int64 pairs (index in A, index in B), sorted by the A index. Swapping A and B
        gives the same pairs swapped: the rule is symmetric by construction.
    """
    if len(desc_a) == 0 or len(desc_b) == 0:
        return np.zeros((0, 2), np.int64)
    if min_similarity is not None:
        if desc_a.dtype == np.uint8:
            raise ValueError("cosine matching (min_similarity) needs float descriptors, "
                             "found binary ones: match those by Hamming distance")
        sim = cosine_similarities(desc_a, desc_b)
        pairs = mutual_best(-sim)  # most similar = least cost
        return pairs[sim[pairs[:, 0], pairs[:, 1]] > min_similarity]
    d = descriptor_distances(desc_a, desc_b)
    pairs = mutual_best(d)
    if max_distance is not None:
        pairs = pairs[d[pairs[:, 0], pairs[:, 1]] <= max_distance]
    return pairs


def mutual_best(cost: np.ndarray) -> np.ndarray:
    """(M, 2) int64 pairs (i, j) where j is i's least-cost column and i is j's least-cost row
    of the (Na, Nb) `cost` matrix, sorted by i."""
    a_to_b, b_to_a = row_and_column_argmins(cost)  # (Na,), (Nb,)
    ia = np.flatnonzero(b_to_a[a_to_b] == np.arange(cost.shape[0]))
    return np.stack([ia, a_to_b[ia]], axis=1).astype(np.int64)


def match_features(
    prev: dict, cur: dict, max_distance: float | None = None, min_similarity: float | None = None
) -> np.ndarray:
    """MNN between two keypoint dicts (see keypoints.py), plane by plane (`max_distance`,
    `min_similarity`: see :func:`mnn_match`; the cosine rule applies to float descriptors only,
    binary ones such as ORB's are always matched by Hamming distance).

    Returns:
        (M, 2) int64 pairs (index into `prev`, index into `cur`).
    """
    out = []
    for plane in np.intersect1d(prev["plane"], cur["plane"]):
        ia = np.flatnonzero(prev["plane"] == plane)
        ib = np.flatnonzero(cur["plane"] == plane)
        desc_a, desc_b = prev["descriptors"][ia], cur["descriptors"][ib]
        cosine = min_similarity if desc_a.dtype != np.uint8 else None
        pairs = mnn_match(desc_a, desc_b, max_distance, cosine)
        out.append(np.stack([ia[pairs[:, 0]], ib[pairs[:, 1]]], axis=1))
    return np.concatenate(out) if out else np.zeros((0, 2), np.int64)
