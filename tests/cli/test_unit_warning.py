"""`lidarenh upsample` and `lidarenh sample` say in one warning line when a recording's signal is
far outside the model's training values (KITTI remission for the photon-count signal model)."""

from __future__ import annotations

from pathlib import Path

from lidarenh.cli import main
from tests.conftest import shared_path

REFERENCE = Path(__file__).resolve().parents[2] / "checkpoints" / "reference"
KITTI = "spinning/kitti-raw-intensity/clouds"


def _warnings(capsys) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]


def test_upsample_warns_once_on_kitti_and_not_on_the_lab_bag(tmp_path, capsys):
    model = REFERENCE / "sr-signal-x2-fast.ckpt"
    kitti = shared_path(KITTI)
    assert main(["upsample", str(model), str(kitti), "--scan", "0", "--out",
                 str(tmp_path / "k")]) == 0
    found = _warnings(capsys)
    assert len(found) == 1 and "unit mismatch" in found[0] and str(kitti) in found[0]
    lab = shared_path("bags/os0-128-lab-2scans")
    assert main(["upsample", str(model), str(lab), "--scan", "1", "--out",
                 str(tmp_path / "l")]) == 0
    assert _warnings(capsys) == []


def test_sample_warns_once_on_kitti(tmp_path, capsys):
    kitti = shared_path(KITTI)
    argv = ["sample", str(kitti), "--models", str(REFERENCE / "sr-signal-x2-fast"),
            "--combo", "comb_0", "--scans", "2", "--format", "npz", "--out", str(tmp_path / "s")]
    assert main(argv) == 0
    found = _warnings(capsys)
    assert len(found) == 1 and "sr-signal-x2-fast" in found[0] and "times below" in found[0]


def test_sr_quality_stops_before_scoring_a_unit_mismatch_unless_told(capsys):
    from tests.conftest import tool

    model = REFERENCE / "sr-signal-x2-fast.ckpt"
    scan = f"{shared_path(KITTI)}:0"
    main_ = tool("sr_quality").main
    assert main_([str(model), scan]) == 2
    out = capsys.readouterr()
    errors = out.err.strip().splitlines()
    assert len(errors) == 1 and "unit mismatch" in errors[0] and "nothing scored" in errors[0]
    assert "PSNR" not in out.out  # no table
    assert main_([str(model), scan, "--allow-unit-mismatch"]) == 0
    out = capsys.readouterr()
    assert "PSNR" in out.out and len(_warnings_of(out.err)) == 1


def _warnings_of(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("warning:")]
