"""Every detector honours the dict contract; colour images are detected plane by plane."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.sampling.keypoints import DETECTORS, make_detector, to_uint8
from tests.conftest import WEIGHTS, shared_path


def _image(h=64, w=256, seed=0):
    """A smooth random texture in [0, 1] (float32)."""
    noise = np.random.default_rng(seed).random((h, w)).astype(np.float32)
    img = cv2.GaussianBlur(noise, (0, 0), 2.0)
    return (img - img.min()) / (img.max() - img.min())


def _detector(name):
    weights = shared_path("aliked-t16.pth", root=WEIGHTS) if name == "aliked" else None
    return make_detector(name, max_keypoints=100, weights=weights and str(weights))


# the kornia / ALIKED nets take seconds on a loaded 2-core CPU: slow-marked
PARAMS = [
    pytest.param(n, marks=pytest.mark.slow) if n in ("dog", "harris", "aliked") else n
    for n in DETECTORS
]


@pytest.mark.parametrize("name", PARAMS)
def test_contract_on_grey_and_colour(name):
    detector = _detector(name)
    grey = detector({"image": _image()})
    n = len(grey["keypoints"])
    assert 0 < n <= 100 + 1  # SIFT may keep one tie beyond its cap
    assert grey["keypoints"].shape == (n, 2) and grey["keypoints"].dtype == np.float32
    assert grey["scores"].shape == (n,)
    assert len(grey["descriptors"]) == n and grey["descriptors"].dtype in (np.uint8, np.float32)
    assert (grey["plane"] == 0).all()
    x, y = grey["keypoints"].T
    assert x.min() >= -0.5 and x.max() < 256 - 0.5 and y.min() >= -0.5 and y.max() < 64 - 0.5
    rgb = np.stack([_image(seed=1), _image(seed=2), _image(seed=3)], axis=-1)
    colour = detector({"image": rgb})
    assert set(np.unique(colour["plane"])) == {0, 1, 2}  # R, G and B each give keypoints


def test_conversion_to_8_bit_is_done_once_and_documented():
    assert to_uint8(np.array([[0.0, 0.5, 1.0]], np.float32)).tolist() == [[0, 128, 255]]
    sixteen = np.array([[0, 1000, 2000, 60000]], np.uint16)
    out = to_uint8(sixteen)
    assert out.dtype == np.uint8 and out[0, 0] == 0 and out[0, -1] == 255
    metres = np.array([[0.0, 2.0, 4.0]], np.float32)  # not in [0, 1]: stretched
    assert to_uint8(metres)[0, 2] == 255


def test_aliked_without_weights_file_is_one_sentence(tmp_path):
    with pytest.raises(LidarEnhError, match="aliked-n16.pth.*no such file"):
        make_detector("aliked", weights=str(tmp_path / "aliked-n16.pth"))
    with pytest.raises(LidarEnhError, match="unknown detector"):
        make_detector("akaze")


@pytest.mark.parametrize("levels", [1, 2])
def test_orb_with_fewer_pyramid_levels_still_tracks_a_turn(levels):
    """The realtime ORB (fewer scale levels) keeps finding and matching the same corners: a
    panorama turned by 7 columns gives matches 7 columns apart."""
    from lidarenh.sampling.matching import match_features

    detector = make_detector("orb", max_keypoints=200, pyramid_levels=levels)
    image = to_uint8(_image(64, 512, seed=4))
    before, after = detector({"image": image}), detector({"image": np.roll(image, 7, axis=1)})
    pairs = match_features(before, after)
    shift = after["keypoints"][pairs[:, 1]] - before["keypoints"][pairs[:, 0]]
    on_turn = np.isclose(shift[:, 0], 7, atol=0.5) & np.isclose(shift[:, 1], 0, atol=0.5)
    assert len(pairs) >= 50 and on_turn.mean() > 0.9


def test_pyramid_levels_are_orb_only_and_positive():
    with pytest.raises(LidarEnhError, match="pyramid_levels.*orb"):
        make_detector("sift", pyramid_levels=2)
    with pytest.raises(LidarEnhError, match="pyramid_levels.*at least 1"):
        make_detector("orb", pyramid_levels=0)
