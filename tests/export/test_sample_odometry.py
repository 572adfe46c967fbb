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


def test_sample_with_a_bad_pyramid_level_count_is_one_sentence(tmp_path, capsys):
    from tests.conftest import ROOT, shared_path

    model = ROOT / "checkpoints" / "reference" / "sr-signal-x2"
    if not (model / "model.json").is_file():
        pytest.skip("no exported reference signal SR model")
    argv = ["sample", str(shared_path("bags/os0-128-lab-2scans")), "--models", str(model),
            "--combo", "comb_0", "--pyramid-levels", "0", "--out", str(tmp_path / "out.bag")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "pyramid_levels 0" in err and "at least 1" in err
    assert not (tmp_path / "out.bag").exists()
