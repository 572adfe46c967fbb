"""The downstream score's steps, each alone: sample, register, score, notes, ground truth.

Frames are ray-cast views of the room of conftest.py (range only, exact geometry) from a
sensor moving 0.15 m per scan along x; ground truth is that motion.
"""

from __future__ import annotations

import numpy as np
import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.io.trajectory import Trajectory
from lidarenh.odometry.keypoint_samples import sample_recording
from lidarenh.odometry.method_scores import score_methods
from lidarenh.odometry.registration import (
    MethodRun,
    Registered,
    kiss_times,
    register_runs,
    voxel_sample,
)
from lidarenh.odometry.scans import (
    OdometryRecording,
    ground_truth_poses,
    note_skipped,
    with_signal_channel,
)
from lidarenh.odometry.settings import (
    ModelSpec,
    OdometrySettings,
    RecordingSpec,
    SamplingSettings,
    build_enhancer,
)
from lidarenh.sampling.combos import combos_by_name

STEP_M = 0.15


def _poses(n: int) -> np.ndarray:
    poses = np.repeat(np.eye(4)[None], n, axis=0)
    poses[:, 0, 3] = STEP_M * np.arange(n)
    return poses


@pytest.fixture
def frames(room):
    return [room(pose, i) for i, pose in enumerate(_poses(4))]


def _samples(frames, gt=True):
    sampling = SamplingSettings()
    models = [("native", build_enhancer(ModelSpec(), sampling))]
    poses = {f.stamp_ns: p for f, p in zip(frames, _poses(len(frames)), strict=True)}
    return sample_recording(frames, models, combos_by_name(["rng_only", "rng_sig"]), [],
                            sampling, poses.get if gt else None)


def test_sampling_keeps_points_per_frame_and_scores_repeatability(frames):
    samples = _samples(frames)
    assert list(samples.runs) == [("native", "rng_only")]  # no signal: rng_sig cannot run
    run = samples.runs[("native", "rng_only")]
    assert len(run.clouds) == len(run.points) == 4 and min(run.points) > 20
    raw = [int(f.valid.sum()) for f in frames]
    assert samples.raw_points == raw and max(run.points) < min(raw) / 10
    assert samples.stamps_ns == [f.stamp_ns for f in frames]
    assert len(samples.repeatability[("native", "rng")]) == 3  # one score per frame pair
    assert 0.3 < samples.mean_repeatability()["native/rng"] <= 1.0
    assert set(samples.stage_seconds) == {"enhance", "detect_match"}
    assert not _samples(frames, gt=False).repeatability  # no ground truth, no score


def test_registration_follows_the_motion_and_scores_against_ground_truth(frames):
    samples = _samples(frames)
    (result,) = register_runs(samples.runs.values(), OdometrySettings(max_range=30.0))
    assert result.poses.shape == (4, 4, 4) and result.run.clouds == []  # freed once registered
    x = result.poses[:, 0, 3]  # forward along x, little elsewhere, from ~50 points a scan
    assert np.all(np.diff(x) > 0) and abs(x[-1] - 3 * STEP_M) < 0.1
    assert np.abs(result.poses[:, 1:3, 3]).max() < 0.05
    rows, plot = score_methods("room", [result], samples.stamps_ns, samples.raw_points,
                               _poses(4), model_sets=1)
    (row,) = rows
    assert row["method"] == "rng_only" and row["frames"] == 4
    assert row["percent_of_raw"] == pytest.approx(
        100 * np.mean(result.run.points) / np.mean(samples.raw_points))
    assert 0 < row["ape_trans_rmse"] < 0.1
    assert list(plot["methods"]) == ["rng_only"] and len(plot["errors"]["rng_only"]) == 4
    _, no_gt = score_methods("room", [result], samples.stamps_ns, samples.raw_points, None, 1)
    assert no_gt["gt"] is None and no_gt["errors"] == {}
    np.testing.assert_allclose(no_gt["methods"]["rng_only"], result.poses[:, :3, 3])


def test_combinations_keyed_by_model_set_when_there_are_several(frames):
    run = MethodRun("comb_0", "combo", "carn", points=[10, 10])
    reg = Registered(run, _poses(2), 0.001)
    _, plot = score_methods("x", [reg], [0, 10**8], [100, 100], None, model_sets=2)
    assert list(plot["methods"]) == ["carn/comb_0"]


class _Source(list):
    ground_truth = None


def test_notes_name_what_cannot_run_and_the_signal_channel(frames):
    rec = OdometryRecording(RecordingSpec("room", signal_channel="reflectivity"),
                            _Source(frames), len(frames), frames[0])
    enhancers = [("native", build_enhancer(ModelSpec(), SamplingSettings()))]
    swapped = with_signal_channel(rec, enhancers)
    assert swapped[0][1].signal_channel == "reflectivity"
    note_skipped(rec, swapped, combos_by_name(["rng_only", "comb_0"]), [])
    assert rec.notes == [
        "room: reflectivity is the signal image (sig and its kinds)",
        "room: comb_0 not run for model set 'native' (channel signal absent, "
        "no super-resolution model)",
    ]


def test_ground_truth_that_misses_the_scans_is_one_sentence():
    class Rec:
        ground_truth = Trajectory(np.array([0, 10**8]), _poses(2))

    spec = RecordingSpec("room.bag", ground_truth="gt.tum")
    assert ground_truth_poses(Rec, spec, [0, 10**8]).shape == (2, 4, 4)
    with pytest.raises(LidarEnhError, match=r"gt.tum: expected ground truth overlapping"):
        ground_truth_poses(Rec, spec, [5 * 10**9, 6 * 10**9])


def test_voxel_sample_keeps_the_first_point_of_each_voxel(frames):
    xyz = np.array([[0.1, 0.1, 0.1], [0.2, 0.2, 0.2], [1.5, 0.1, 0.1], [0.3, 0.1, 0.9]])
    assert voxel_sample(xyz, 1.0).tolist() == [0, 2]
    t = np.linspace(0.0, 1.0, 5)
    assert kiss_times(frames[0], t) is t  # room frames have no source cloud: times are measured
    assert kiss_times(frames[0], np.zeros(5)) is None  # all equal: nothing to deskew with
