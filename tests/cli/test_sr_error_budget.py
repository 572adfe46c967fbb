"""eval/studies/sr_error_budget.py on a real city scan with the reference range SR model: the
classes split the valid pixels, the bounds order as they must, and the SR gain is sr_quality's."""

from __future__ import annotations

import pytest
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.training.sr_quality import open_scan, score_scan, upsampled
from tests.conftest import ROOT, shared_path, tool

CITY = "bags/os1-128-city-3scans.bag"
REFERENCE = ROOT / "checkpoints" / "reference" / "sr-range-x2.ckpt"


@pytest.fixture(scope="module")
def city_budget():
    budget = tool("studies.sr_error_budget")
    net, info, _ = load_checkpoint(str(REFERENCE), expected_kind="sr")
    frame = open_scan(f"{shared_path(CITY)}:1")  # the validation scan
    up = upsampled(net, info, frame)
    return budget, up, budget.budget(up), score_scan(net, info, frame)


def test_classes_split_the_valid_pixels(city_budget):
    budget, up, rows, _ = city_budget
    classes = budget.pixel_classes(up, budget.window_stack(up["lr"], up["lr_mask"]))
    total = sum(mask.to(torch.int64) for mask in classes.values())
    assert torch.equal(total.bool(), up["valid"]) and int(total.max()) == 1
    assert sum(rows["pixels"].values()) == int(up["valid"].sum())
    assert rows["pixels"]["alone"] > 0 and rows["pixels"]["empty+"] > rows["pixels"]["alone"]
    for method in budget.METHODS[:-1]:  # the ceiling's error is all in "alone"
        assert sum(rows[method][c][0] for c in budget.CLASSES) == pytest.approx(1.0)


def test_bounds_order_and_alone_pixels_are_unknown_to_every_method(city_budget):
    budget, _, rows, _ = city_budget
    mse = {m: rows[m]["mse"] for m in budget.METHODS}
    # the oracle picks the best window depth, which includes nearest's (the centre's)
    assert mse["ceiling"] <= mse["oracle"] <= mse["nearest"]
    assert mse["oracle"] < mse["sr"] < mse["bicubic"]
    # where the whole window is empty, EdgeSR, nearest and the oracle all output 0
    alone = rows["sr"]["alone"][1]
    assert alone == pytest.approx(rows["nearest"]["alone"][1], rel=1e-6)
    assert alone == pytest.approx(rows["oracle"]["alone"][1], rel=1e-6)
    assert rows["ceiling"]["alone"][1] == pytest.approx(alone, rel=1e-6)


def test_sr_gain_is_sr_quality_psnr_gain(city_budget):
    budget, _, rows, scores = city_budget
    quality_gain = scores["sr"][0] - scores["bicubic"][0]
    assert budget.gain_db(rows, "sr") == pytest.approx(quality_gain, abs=1e-3)
    assert budget.gain_db(rows, "nearest") == pytest.approx(
        scores["nearest"][0] - scores["bicubic"][0], abs=1e-3)


def test_cli_prints_every_method_and_the_pooled_row(capsys):
    module = tool("studies.sr_error_budget")
    assert module.main([str(REFERENCE), f"{shared_path(CITY)}:2"]) == 0
    out = capsys.readouterr().out
    for method in module.METHODS:
        assert f"  {method} " in out
    assert "all (mean gain over bicubic)" in out


def test_missing_scan_number_is_one_sentence(capsys):
    module = tool("studies.sr_error_budget")
    assert module.main([str(REFERENCE), str(shared_path(CITY))]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "expected RECORDING:SCAN" in err[0]
