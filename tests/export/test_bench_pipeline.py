"""eval/bench_pipeline.py --preset realtime: one run, every stage, the closing line's figures
consistent with the table; a realtime run without models exits 2 in one sentence."""

from __future__ import annotations

import re

import pytest

from tests.conftest import shared_path, tool

LINE = re.compile(r"^realtime: (comb_\d|rng_rng2r) enhance\+detect\+match\+register "
                  r"([\d.]+) ms/frame, KISS-ICP raw ([\d.]+) ms/frame, ratio ([\d.]+)$")


def bench_pipeline():
    return tool("bench_pipeline")


@pytest.mark.slow
def test_realtime_preset_ends_with_the_fastest_model_comb(exported, capsys):
    lab = shared_path("bags/os0-128-lab-2scans")
    sr = exported[("sr", "onnx")].out
    assert bench_pipeline().main([str(lab), "--scans", "2", "--preset", "realtime",
                                  "--sr", str(sr), "--pyramid-levels", "2"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    found = LINE.match(lines[-1])
    assert found, lines[-1]
    name, total, raw, ratio = found[1], *map(float, found.groups()[1:])
    assert name == "comb_0"  # the only built-in combo a signal SR model alone makes
    # the ratio is printed from the unrounded times: allow for their 0.05 ms rounding each
    rounding = ratio * (0.05 / raw + 0.05 / total) + 0.005
    assert ratio == pytest.approx(total / raw, abs=rounding)
    totals = {m[1]: float(m[2]) for line in lines
              if (m := re.match(r"^  (\w+) \(.*\): total ([\d.]+) ms/frame", line))}
    assert set(totals) == {"rng_sig", "comb_0"} and totals["comb_0"] == pytest.approx(total,
                                                                                    abs=0.06)
    rows = {line.split("|")[1].strip(): line for line in lines if line.startswith("| ")}
    assert {"preprocess", "enhance", "detect", "match", "register", "total"} <= set(rows)
    assert "comb_0 (fastest with models):" in lines and "rng_sig (no model):" in lines
    assert any("detector orb (2 pyramid levels)" in line for line in lines)


def test_realtime_preset_without_models_exits_2(capsys):
    lab = shared_path("bags/os0-128-lab-2scans")
    assert bench_pipeline().main([str(lab), "--scans", "1", "--preset", "realtime"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "expected models (--sr / --colorizer)" in err
