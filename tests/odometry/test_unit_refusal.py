"""The judge refuses a recording whose signal is in other units than its SR model learnt (KITTI
remission in [0, 1] for the photon-count reference model) unless the recording allows it."""

from __future__ import annotations

import json
from pathlib import Path

from tests.conftest import shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "checkpoints" / "reference" / "sr-signal-x2"


def _args(kitti: Path, out: Path, allow: bool) -> list[str]:
    allowed = str(allow).lower()
    entry = f"{{path: {kitti}, name: kitti, max_scans: 2, allow_unit_mismatch: {allowed}}}"
    return [f"--recordings=[{entry}]", f"--out={out}",
            f"--models=[{{name: signal-sr, sr: [{MODEL}]}}]", "--combos=[comb_0]",
            "--baselines=[]", "--prior_work=[]", "--equal_budget=[]", "--odometry.deskew=false",
            "--device=cpu", "--workers=1"]


def test_kitti_remission_with_the_signal_model_stops_before_scoring(tmp_path, capsys):
    kitti = shared_path("spinning/kitti-raw-intensity/clouds")
    out = tmp_path / "res"
    rc = tool("odometry").cli_main(_args(kitti, out, allow=False))
    assert rc == 2 and not out.exists()  # no results folder, nothing half-written
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    for part in ("kitti", "signal", str(MODEL), "times below", "unit mismatch",
                 "allow_unit_mismatch"):
        assert part in err[0], part


def test_the_override_runs_it_and_keeps_the_sentence_as_a_note(tmp_path):
    kitti = shared_path("spinning/kitti-raw-intensity/clouds")
    out = tmp_path / "res"
    rc = tool("odometry").cli_main(_args(kitti, out, allow=True))
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert any("unit mismatch" in n for n in metrics["notes"])
    assert {r["method"] for r in metrics["rows"]} >= {"comb_0"}
