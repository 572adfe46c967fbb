"""Sampler.from_exported: no training code, frame-by-frame tracking, same points as in-process."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from lidarenh.errors import ConfigError
from lidarenh.sampling.sampler import Sampler
from tests.conftest import ROOT, shared_path


def test_sampler_from_exported_models_imports_no_lightning_or_training_code(exported):
    lab = shared_path("bags/os0-128-lab-2scans")
    sr, colour = exported[("sr", "onnx")].out, exported[("colorize", "onnx")].out
    code = textwrap.dedent(f"""
        import sys
        from lidarenh.sampling.sampler import Sampler
        from lidarenh.io.sources import open_recording
        sampler = Sampler.from_exported({str(sr)!r}, {str(colour)!r}, combo="comb_3")
        rec = open_recording({str(lab)!r})
        counts = [len(sampler(frame)) for frame in rec]
        assert min(counts) > 0, counts
        training = [m for m in sys.modules if m.split(".")[0] in ("lightning", "torchmetrics")
                    or m.startswith(("lidarenh.training", "lidarenh.checkpoint", "lidarenh.export",
                                     "lidarenh.nets", "lidarenh.data."))]
        assert not training, training
        print("ok", counts)
    """)
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("ok")


def test_sampler_tracks_the_previous_frame(exported):
    """Called on consecutive frames it keeps only keypoints matched to the previous call;
    reset() starts a new stream (the first frame keeps every detected keypoint)."""
    from lidarenh.io.sources import open_recording

    rec = open_recording(shared_path("bags/os0-128-lab-2scans"))
    first, second = rec[0], rec[1]
    sampler = Sampler.from_exported(exported[("sr", "onnx")].out,
                                    exported[("colorize", "onnx")].out, combo="comb_0")
    sampler(first)
    tracked = sampler(second)
    sampler.reset()
    untracked = sampler(second)
    assert 0 < len(tracked) < len(untracked)
    assert np.isin(tracked, untracked).all()
    keypoints = sampler.keypoints(second)
    assert set(keypoints) == {"rng", "sig", "sig_2r"}
    for found in keypoints.values():
        assert np.isin(found["point"], untracked).all()
        assert (found["xy"][:, 0] > -0.5).all() and (found["xy"][:, 0] < second.shape[1]).all()


def test_missing_or_duplicate_models_are_refused(exported):
    sr, colour = exported[("sr", "onnx")].out, exported[("colorize", "onnx")].out
    with pytest.raises(ConfigError, match="needs a super-resolution model for signal"):
        Sampler.from_exported(colour, combo="comb_3")
    with pytest.raises(ConfigError, match="needs a colorization model"):
        Sampler.from_exported(sr, combo="comb_3")
    with pytest.raises(ConfigError, match="second colorization model"):
        Sampler.from_exported(sr, colour, exported[("colorize", "torchscript")].out)
    with pytest.raises(ConfigError, match="combination 'comb_9'"):
        Sampler.from_exported(sr, colour, combo="comb_9")


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_exported_sampler_gives_the_in_process_points_on_the_city_bag(
    exported, checkpoints, fmt
):
    """comb_3 on the real city bag (near-IR as the signal image: its profile has no signal),
    SR and colorization from exported models vs the checkpoints in-process: the sampled point
    indices differ by less than 1 % (differences can only come from the <= 1e-4 parity
    tolerance moving a keypoint)."""
    from lidarenh.io.sources import open_recording

    rec = open_recording(shared_path("bags/os1-128-city-3scans.bag"))
    options = {"combo": "comb_3", "signal_channel": "near_ir"}
    ours = Sampler.from_exported(exported[("sr", fmt)].out, exported[("colorize", fmt)].out,
                                 **options)
    theirs = Sampler.from_checkpoints(checkpoints["sr"], checkpoints["colorize"], **options)
    for frame in rec:
        a, b = ours(frame), theirs(frame)
        assert len(b) > 50
        assert len(np.setxor1d(a, b)) < 0.01 * len(b), frame.index
        assert ours.last.counts.keys() == {"rng", "sig", "sig_c", "sig_2r", "sig_2r_c"}
