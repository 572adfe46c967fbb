"""`lidarenh sample` + KISS-ICP on the written bag = the downstream score's row for the combo."""

from __future__ import annotations

import pytest

from lidarenh.cli import main


@pytest.mark.slow
def test_sampled_bag_reproduces_the_downstream_score(exported, tmp_path):
    import torch

    from lidarenh.odometry.pipeline import (
        OdometrySettings,
        RecordingSpec,
        SamplingSettings,
        evaluate_recording,
    )
    from lidarenh.odometry.score_sampled import score_sampled
    from lidarenh.sampling.sampler import Sampler
    from lidarenh.sim import simulate_sequence

    torch.set_num_threads(1)  # as evaluate_recording does, so both runs compute alike
    sequence = simulate_sequence("hall", 10, sensor="os0-64", columns=512, out=tmp_path / "hall",
                                 layout="ouster-ros", seed=4)
    models = [exported[("sr", "onnx")].out, exported[("colorize", "onnx")].out]
    sampler = Sampler.from_exported(*models, combo="comb_3")
    score = evaluate_recording(RecordingSpec(str(sequence)), [("exported", sampler.enhancer)],
                               [sampler.combo], [], [], SamplingSettings(), OdometrySettings(),
                               None)
    (row,) = [r for r in score["rows"] if r["method"] == "comb_3"]

    bag = tmp_path / "hall-comb_3.bag"
    argv = ["sample", str(sequence), "--models", *map(str, models), "--combo", "comb_3",
            "--out", str(bag)]
    assert main(argv) == 0
    ours = score_sampled(bag)
    assert ours["frames"] == row["frames"] == 10
    assert ours["points_per_frame"] == row["points_per_frame"] > 50
    for key in ("ape_trans_mean", "ape_trans_rmse", "ape_rot_mean", "rpe_trans_rmse"):
        assert ours[key] == pytest.approx(row[key], rel=1e-6, abs=1e-9), key
