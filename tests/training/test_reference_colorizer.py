"""The committed reference colorizer: weights-only, the current colour spec (range-rank input,
each scan's near field measured; trained at spec version 4) documented in it, its calibration
(gains and input mix) fitted by the worst of the recordings it never trained on, the scans it
never saw listed, and it beats the mean colour on one of them (the real city bag)."""

from __future__ import annotations

import torch
import yaml

from tests.conftest import REFERENCE_CONFIGS, ROOT, shared_path, tool

REFERENCE = ROOT / "checkpoints" / "reference" / "colorize.ckpt"


def test_reference_is_weights_only_and_documents_its_spec():
    assert REFERENCE.stat().st_size < 10 * 2**20
    ckpt = torch.load(REFERENCE, map_location="cpu", weights_only=True)
    assert set(ckpt) == {"state_dict", "lidarenh"}
    info = ckpt["lidarenh"]
    assert info["kind"] == "colorize" and info["spec"]["version"] == 5
    assert info["spec_converted_from"] == 4  # by `lidarenh convert-spec`, same outputs
    assert info["spec"]["net_input"] == "range_rank" and info["spec"]["near_field"] == "estimated"
    assert "version 5" in info["spec_doc"] and "the scan's own near field" in info["spec_doc"]
    config = yaml.safe_load(REFERENCE_CONFIGS["colorize.ckpt"].read_text())
    assert info["held_out"] == config["data"]["holdout"] == ["os1-128-city-3scans.bag"]
    assert config["data"]["spec"] == "lab4-range" and config["model"]["net"]["init_args"][
        "widths"] == info["net"]["init_args"]["widths"]
    # calibrated on recordings it never trained on (the simulated validation scenes)
    args, fit = info["net"]["init_args"], info["calibration"]
    assert args["chroma_gain"] == fit["gains"] and args["input_chroma"] == fit["input_chroma"]
    assert all(a <= b for a, b in zip(fit["l1_after"], fit["l1_before"], strict=True))
    assert not set(fit["recordings"]) & {"os1-128-city-3scans.bag", "os0-128-lab-2scans"}
    # by the worst validation recording: no channel worse than grey on any of them
    assert fit["objective"] == "worst" and set(fit["recording_l1"]) == set(fit["recordings"])
    assert all(r <= 1.0 + 1e-6 for r in fit["worst_ratio"])


def test_reference_beats_the_mean_colour_on_a_recording_it_never_saw(capsys):
    script = tool("colorize_holdout")
    city = shared_path("bags/os1-128-city-3scans.bag")
    assert script.main([str(REFERENCE), f"{city}:2"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines()
               if line.startswith("os1-128-city-3scans.bag:2"))
    l1, grey, mean = (float(v) for v in row.split()[2:5])
    assert l1 < 0.95 * mean and mean > 25  # rank chroma: the mean colour is grey, ~30 Lab off


def test_reference_holds_on_a_simulated_scene_it_never_saw(tmp_path, capsys):
    """A forest of another seed and sensor than any scene its calibration saw (it trained on
    no simulation): at most 0.7 x the mean colour, issue 14's target for an unseen scene."""
    from lidarenh.sim.sequence import simulate_sequence

    forest = simulate_sequence("forest", 1, sensor="os1-64", seed=5, out=tmp_path / "forest")
    script = tool("colorize_holdout")
    assert script.main([str(REFERENCE), str(forest)]) == 0
    summary = next(line for line in capsys.readouterr().out.splitlines()
                   if line.startswith("all:"))
    ratio = float(summary.split("mean-baseline = ")[1].split(",")[0])
    assert ratio <= 0.7
