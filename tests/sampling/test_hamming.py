"""The compiled Hamming distances are the unpacked-bits formula's float32, on ORB descriptors
of real BALM scans and on random ones of other lengths; matches on real frames are unchanged;
the exported SR output mask is the repeated-validity product."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.preprocess.paper import preprocess_signal
from lidarenh.sampling.hamming import hamming_distances
from lidarenh.sampling.matching import descriptor_distances, match_features, mutual_best
from tests.conftest import ROOT, shared_path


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


def test_exported_sr_output_is_masked_by_the_repeated_validity():
    from lidarenh.io.sources import open_recording
    from lidarenh.runtime import ExportedSuperResolver, _denormalize, _normalize

    folder = ROOT / "checkpoints" / "reference" / "sr-signal-x2"
    if not (folder / "model.json").is_file():
        pytest.skip("no exported reference signal SR model")
    frame = open_recording(shared_path("real/balm-os0-64-70scans"))[5]
    sr = ExportedSuperResolver(folder, threads=1)
    image, valid = frame.signal[:32, :256], frame.valid[:32, :256]  # a crop: a quick run
    x = _normalize(image, sr.norm) * valid
    y = np.maximum(_denormalize(sr.model(x[None, None].astype(np.float32))[0, 0], sr.norm), 0.0)
    keep = np.repeat(np.repeat(valid, 2, 0), 2, 1)
    expected = (y * keep).astype(np.float32)  # the formula before the compiled mask
    found = sr(image, valid)
    assert 0 < (found > 0).mean() < 1 and np.array_equal(found, expected)
