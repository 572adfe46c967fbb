"""The plane-detector base is abstract: a detector must say how it detects on one plane."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.sampling.keypoints import _PlaneDetector


class _Corners(_PlaneDetector):
    """Finds the brightest pixel of each plane (enough to drive the base class)."""

    name = "corners"
    descriptor_size = 4

    def detect_plane(self, plane: np.ndarray) -> dict | None:
        if not plane.any():
            return None
        y, x = np.unravel_index(np.argmax(plane), plane.shape)
        return {"keypoints": np.array([[x, y]], np.float32), "scores": np.ones(1, np.float32),
                "descriptors": np.zeros((1, 4), np.float32)}


def test_a_detector_without_detect_plane_cannot_be_made():
    class Incomplete(_PlaneDetector):
        name = "incomplete"

    with pytest.raises(TypeError, match="detect_plane"):
        Incomplete()


def test_the_base_runs_detect_plane_per_colour_plane_and_tags_planes():
    image = np.zeros((8, 16, 3), np.uint8)
    image[2, 5, 0], image[6, 9, 2] = 200, 90  # R and B have one bright pixel, G none
    found = _Corners()({"image": image})
    assert found["keypoints"].tolist() == [[5.0, 2.0], [9.0, 6.0]]
    assert found["plane"].tolist() == [0, 2]
    assert found["descriptors"].shape == (2, 4)
