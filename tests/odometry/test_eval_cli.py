"""eval/odometry.py end to end on the real city recording: results folder and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"


def _cli():
    return tool("odometry").cli_main


@pytest.mark.slow
def test_city_recording_writes_tables_trajectories_and_plots(tmp_path):
    pcap = shared_path(PCAP)
    out = tmp_path / "res"
    rc = _cli()(
        [
            f"--recordings=[{{path: {pcap}, name: city}}]",
            f"--out={out}",
            '--prior_work=["4_7"]',
            "--sampling.signal_channel=reflectivity",
        ]
    )
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    methods = {r["method"]: r for r in metrics["rows"]}
    assert {"rng_sig", "rng_only", "raw", "voxel", "4_7"} <= set(methods)
    assert all(np.isfinite(r["ape_trans_rmse"]) for r in methods.values())
    assert methods["rng_sig"]["percent_of_raw"] < 3.0
    assert methods["raw"]["percent_of_raw"] == 100.0
    for name in (
        "config.yaml",
        "errors.md",
        "errors.csv",
        "points.md",
        "leaderboard.md",
        "repeatability.md",
        "city_trajectory.png",
        "city_error.png",
        "city/baselines/raw.tum",
        "city/baselines/raw.kitti",
        "city/native/rng_sig.tum",
    ):
        assert (out / name).is_file(), name
    assert any("comb_1 not run" in n for n in metrics["notes"])  # no colorization model
    assert "| comb" not in (out / "errors.md").read_text()  # skipped, not faked


def test_ground_truth_that_does_not_overlap_the_scans_exits_2(tmp_path, capsys):
    pcap = shared_path(PCAP)
    tum = tmp_path / "late.tum"
    tum.write_text("".join(f"{1e9 + i} {i} 0 0 0 0 0 1\n" for i in range(3)))
    out = tmp_path / "out"
    rc = _cli()([f"--recordings=[{{path: {pcap}, ground_truth: {tum}}}]", f"--out={out}"])
    assert rc == 2 and not out.exists()  # nothing half-written
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error:" in err[0] and "Traceback" not in err[0]


def test_checkpoint_of_the_wrong_kind_exits_2(tmp_path, capsys):
    from lidarenh.checkpoint import inference_spec
    from lidarenh.nets.colorizer import Colorizer

    pcap = shared_path(PCAP)
    net = Colorizer()
    ckpt = tmp_path / "colour.ckpt"
    torch.save(
        {
            "lidarenh": inference_spec("colorize", net, "net."),
            "state_dict": {f"net.{k}": v for k, v in net.state_dict().items()},
        },
        ckpt,
    )
    rc = _cli()(
        [
            f"--recordings=[{{path: {pcap}}}]",
            f"--out={tmp_path / 'r'}",
            f"--models=[{{name: wrong, sr: [{ckpt}]}}]",
        ]
    )
    assert rc == 2
    err = capsys.readouterr().err
    assert "colour.ckpt" in err and "'sr'" in err and "Traceback" not in err


@pytest.mark.slow
def test_recording_without_ground_truth_runs_and_says_so(tmp_path, capsys):
    bag = shared_path("bags/os0-128-lab-2scans")  # ROS2 bag, signal present, no poses
    out = tmp_path / "lab"
    rc = _cli()(
        [
            f"--recordings=[{{path: {bag}, name: lab}}]",
            f"--out={out}",
            "--prior_work=[]",
            "--baselines=[voxel]",
        ]
    )
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert any("no ground truth" in n for n in metrics["notes"])
    assert {r["method"] for r in metrics["rows"]} >= {"rng_sig", "voxel"}
    assert all("ape_trans_rmse" not in r for r in metrics["rows"])
    assert "no gt" in (out / "errors.md").read_text()
    assert (out / "lab" / "native" / "rng_sig.kitti").is_file()
    assert "no ground truth" in capsys.readouterr().out


def test_per_recording_signal_channel(tmp_path, capsys):
    """The city bag records no signal: `signal_channel: reflectivity` on that recording alone
    makes its rng_sig run, while the global sampling setting stays signal."""
    bag = shared_path("bags/os1-128-city-3scans.bag")
    out = tmp_path / "res"
    rc = _cli()([f"--recordings=[{{path: {bag}, name: city, signal_channel: reflectivity}}]",
                 f"--out={out}", "--prior_work=[]", "--baselines=[voxel]"])
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    rows = {r["method"]: r for r in metrics["rows"]}
    assert {"rng_sig", "rng_only", "voxel"} <= set(rows)
    assert rows["rng_sig"]["points_per_kind"]["sig"] > 0
    assert any("reflectivity is the signal image" in n for n in metrics["notes"])
    capsys.readouterr()
    rc = _cli()([f"--recordings=[{{path: {bag}, signal_channel: intensity}}]",
                 f"--out={tmp_path / 'bad'}"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "signal_channel" in err[0] and "'intensity'" in err[0], err
    rc = _cli()([f"--recordings=[{{path: {bag}}}]", "--sampling.signal_channel=ambient",
                 f"--out={tmp_path / 'bad2'}"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].count("sampling: signal_channel") == 1, err
    assert "'ambient'" in err[0] and not (tmp_path / "bad2" / "metrics.json").exists()
