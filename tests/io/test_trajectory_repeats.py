"""Ground truth with a repeated stamp: kept once when the poses agree, refused when they differ."""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.io.trajectory import read_trajectory
from tests.conftest import shared_path

BALM_POSES = "real/balm-os0-64-70scans/poses.tum"


def repeat_line(tmp_path, line_index: int, change_x: float = 0.0):
    """BALM's real poses.tum with data line `line_index` written twice (x shifted by change_x)."""
    lines = shared_path(BALM_POSES).read_text().splitlines()
    values = lines[line_index].split()
    values[1] = repr(float(values[1]) + change_x) if change_x else values[1]
    lines.insert(line_index + 1, " ".join(values))
    path = tmp_path / "poses.tum"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_exact_repeat_is_kept_once_and_interpolates(tmp_path):
    original = read_trajectory(shared_path(BALM_POSES))
    repeated = read_trajectory(repeat_line(tmp_path, 10))
    np.testing.assert_array_equal(repeated.stamps_ns, original.stamps_ns)
    np.testing.assert_array_equal(repeated.poses, original.poses)
    between = (original.stamps_ns[:-1] + original.stamps_ns[1:]) // 2
    np.testing.assert_allclose(repeated.at(between), original.at(between), atol=1e-12)


def test_conflicting_repeat_is_one_sentence_naming_the_file(tmp_path):
    path = repeat_line(tmp_path, 10, change_x=0.25)
    with pytest.raises(LidarEnhError) as caught:
        read_trajectory(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: expected one pose per stamp, found 1 stamp")
    assert "\n" not in message
