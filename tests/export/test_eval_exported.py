"""eval/odometry.py model sets given as `lidarenh export` folders instead of checkpoints."""

from __future__ import annotations

import json

import numpy as np

from lidarenh.odometry.settings import ModelSpec, SamplingSettings, build_enhancer
from lidarenh.runtime import ExportedColorizer, ExportedSuperResolver
from tests.conftest import shared_path, tool

KINDS = ["rng", "sig", "sig_2r", "sig_c", "sig_2r_c"]


def test_exported_folders_make_the_images_of_their_checkpoints(exported, checkpoints):
    from lidarenh.io.sources import open_recording

    frame = open_recording(shared_path("bags/os0-128-lab-2scans"))[0]
    sampling = SamplingSettings()
    eager = build_enhancer(ModelSpec("ckpt", [checkpoints["sr"]], checkpoints["colorize"]),
                           sampling)
    folders = ModelSpec("onnx", [str(exported[("sr", "onnx")].out)],
                        str(exported[("colorize", "onnx")].out))
    onnx = build_enhancer(folders, sampling, threads=1)
    assert isinstance(onnx.super_resolvers["signal"], ExportedSuperResolver)
    assert isinstance(onnx.colorizer, ExportedColorizer)
    a, b = eager(frame, KINDS), onnx(frame, KINDS)
    assert sorted(a) == sorted(b) == sorted(KINDS)
    for kind in KINDS:
        assert a[kind].shape == b[kind].shape, kind
        diff = np.abs(a[kind].astype(int) - b[kind].astype(int))
        # float32 differences of ~1e-6 flip a handful of 8-bit roundings (a pixel of
        # sig_2r by 3 levels after the paper's gamma); another model would change most pixels
        assert diff.max() <= 4 and (diff > 0).mean() < 1e-3, kind


def test_eval_runs_on_exported_models_and_refuses_a_folder_of_the_wrong_kind(
    exported, tmp_path, capsys
):
    cli = tool("odometry").cli_main
    lab = shared_path("bags/os0-128-lab-2scans")
    sr, colour = exported[("sr", "onnx")].out, exported[("colorize", "onnx")].out
    out = tmp_path / "res"
    rc = cli([f"--recordings=[{{path: {lab}, name: lab}}]", f"--out={out}",
              "--prior_work=[]", "--baselines=[voxel]",
              f"--models=[{{name: exported, sr: [{sr}], colorizer: {colour}}}]"])
    assert rc == 0
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    methods = {r["method"] for r in rows if r["model"] == "exported"}
    assert {"comb_0", "comb_1", "comb_3"} <= methods  # sig_2r and colour kinds were made
    capsys.readouterr()
    rc = cli([f"--recordings=[{{path: {lab}}}]", f"--out={tmp_path / 'wrong'}",
              f"--models=[{{name: wrong, sr: [{colour}]}}]"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(colour) in err[0] and "'sr'" in err[0], err
    assert not (tmp_path / "wrong" / "metrics.json").exists()
