"""eval/colorize_holdout.py on real scans: a scan lacking a channel of the spec is skipped with
one line (exit 2 when none is left); --leave-one-out scores each recording with its own model;
version-1 checkpoints (no spec version keys) still score."""

from __future__ import annotations

from dataclasses import asdict

import pytest
import torch

from lidarenh.checkpoint import inference_spec
from lidarenh.nets.colorizer import Colorizer
from lidarenh.preprocess.colour import SPECS
from tests.conftest import shared_path, tool
from tests.export.models import save_checkpoint

CITY = "bags/os1-128-city-3scans.bag"  # no signal channel
LAB = "bags/os0-128-lab-2scans"
BALM = "real/balm-os0-64-70scans/clouds"  # signal only: no near-IR, no reflectivity


def _checkpoint(path, spec: dict):
    torch.manual_seed(0)
    net = Colorizer.from_preset("tiny").eval()
    info = inference_spec("colorize", net, "net.", spec=spec, mean_chroma=[0.01, -0.02],
                          phases=[{"name": "generator", "epochs": 1}])
    return str(save_checkpoint(net, info, path))


@pytest.fixture(scope="module")
def script():
    return tool("colorize_holdout")


@pytest.fixture(scope="module")
def signal_only(tmp_path_factory):
    """A checkpoint of the "lab" spec without a fallback luminance."""
    spec = {**asdict(SPECS["lab"]), "fallback_luminance": None}
    return _checkpoint(tmp_path_factory.mktemp("holdout") / "v1.ckpt", spec)


def test_scan_lacking_a_channel_is_skipped_with_one_line(script, signal_only, capsys):
    city, lab = shared_path(CITY), shared_path(LAB)
    rc = script.main([signal_only, f"{city}:0", f"{lab}:1"])
    out, err = capsys.readouterr()
    assert rc == 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("skipping os1-128-city-3scans.bag:0: ")
    assert "signal" in lines[0] and "Traceback" not in err
    rows = [line for line in out.splitlines() if line.startswith("os0-128-lab-2scans:1")]
    assert len(rows) == 1
    l1, grey, mean = (float(v) for v in rows[0].split()[2:5])
    assert l1 > 0 and grey > 0 and mean > 0
    assert "all: 1 scan(s)" in out


def test_no_scan_left_exits_2(script, signal_only, capsys):
    rc = script.main([signal_only, f"{shared_path(CITY)}:1", f"{shared_path(BALM)}:0"])
    out, err = capsys.readouterr()
    assert rc == 2
    assert err.count("skipping ") == 2 and "no scan left" in err
    assert "near_ir" in err  # the BALM cloud has signal but no near-IR or reflectivity


@pytest.mark.slow  # four full scans through two models, with panels
def test_leave_one_out_scores_each_recording_with_its_model(script, signal_only, tmp_path,
                                                          capsys):
    v2 = _checkpoint(tmp_path / "v2.ckpt", asdict(SPECS["lab2"]))
    config = tmp_path / "loo.yaml"
    config.write_text(
        "recordings:\n"
        f"  - {{name: city, recording: {shared_path(CITY)}, checkpoint: {v2}}}\n"
        f"  - {{name: lab, recording: {shared_path(LAB)}, scans: [1], checkpoint: {signal_only}}}\n"
    )
    rc = script.main(["--leave-one-out", str(config), "--panels", str(tmp_path / "panels")])
    out, _ = capsys.readouterr()
    assert rc == 0
    assert "city: 3 scan(s)" in out and "lab: 1 scan(s)" in out
    # the v2 spec falls back to reflectivity for the signal-less city scans
    city_rows = [line for line in out.splitlines() if line.startswith("os1-128-city-3scans.bag:")]
    assert len(city_rows) == 3 and all(line.split()[1] == "refle" for line in city_rows)
    panels = sorted(p.name for p in (tmp_path / "panels").iterdir())
    assert panels == ["os0-128-lab-2scans_1_panel.png", *(f"os1-128-city-3scans_{i}_panel.png"
                                                          for i in range(3))]


def test_bad_leave_one_out_config_is_one_sentence(script, tmp_path, capsys):
    config = tmp_path / "loo.yaml"
    config.write_text("recordings: []\n")
    assert script.main(["--leave-one-out", str(config)]) == 2
    err = capsys.readouterr().err
    assert str(config) in err and "recordings" in err and "Traceback" not in err
