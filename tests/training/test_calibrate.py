"""Chroma gains fitted on recordings a colorizer never saw (lidarenh.training.calibrate,
train/calibrate_chroma.py): the least-L1 gain, the network argument, the guard against a
training recording, and a calibration on a real scan."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.io.sources import open_recording
from lidarenh.nets.colorizer import Colorizer, input_contrast
from lidarenh.preprocess.colour import AB_UNIT, pseudo_colour, resolve_spec
from lidarenh.training.calibrate import (
    MIX_STEPS,
    fit_gains,
    fit_mixes,
    fit_worst_case,
    least_l1_gain,
    predictions,
    trained_names,
)
from tests.conftest import shared_path, tool
from tests.export.models import colorize_checkpoint

LAB = "bags/os0-128-lab-2scans"
CITY = "bags/os1-128-city-3scans.bag"
OS0_32 = "ouster/OS-0-32-U1_v2.2.0_1024x10.pcap"


def _grid_best(pred, target):
    grid = np.linspace(0.0, 1.0, 10001)
    cost = np.abs(target[None] - grid[:, None] * pred[None]).sum(axis=1)
    return grid[np.argmin(cost)], cost.min()


@pytest.mark.parametrize("truth", [0.3, 0.8, -0.5, 1.7])
def test_least_l1_gain_is_the_constrained_minimiser(truth):
    """Against a fine grid over [0, 1]: a gain inside, and ones clipped at 0 (anti-correlated)
    and at 1 (the prediction too timid)."""
    rng = np.random.default_rng(3)
    pred = rng.normal(0, 0.4, 5000)
    target = truth * pred + rng.laplace(0, 0.2, 5000)
    gain = least_l1_gain(pred, target)
    best, best_cost = _grid_best(pred, target)
    assert 0.0 <= gain <= 1.0
    assert np.abs(target - gain * pred).sum() <= best_cost + 1e-6
    assert abs(gain - best) < 2e-3
    if truth < 0:
        assert gain == 0.0
    if truth > 1:
        assert gain == 1.0
    assert least_l1_gain(np.zeros(10), rng.normal(size=10)) == 1.0


def test_colorizer_gain_scales_each_channel_and_older_configs_rebuild():
    torch.manual_seed(0)
    plain = Colorizer.from_preset("tiny").eval()
    assert "chroma_gain" not in plain.config  # older checkpoints' specs rebuild unchanged
    gained = Colorizer.from_preset("tiny", chroma_gain=[0.25, 1.0]).eval()
    gained.load_state_dict(plain.state_dict())  # a factor, not a weight
    x = torch.rand(1, 1, 32, 64)
    with torch.no_grad():
        y, z = plain(x), gained(x)
    assert torch.allclose(z[:, 0], 0.25 * y[:, 0]) and torch.equal(z[:, 1], y[:, 1])
    assert gained.config["chroma_gain"] == [0.25, 1.0]
    for bad in ([0.5], [1.5, 0.5], [-0.1, 1.0]):
        with pytest.raises(ValueError, match="chroma_gain"):
            Colorizer.from_preset("tiny", chroma_gain=bad)


def test_trained_names_follow_sources_simulations_and_whole_holdouts():
    datamodule = {
        "sources": ["../shared/data/bags/os1-128-city-3scans.bag", "../shared/data/bags/lab/"],
        "simulations": [{"scene": "hall", "scans": 5, "sensor": "os0-64"},
                        {"scene": "road", "scans": 3, "sensor": "os2-128", "seed": 7}],
        "holdout": ["os1-128-city-3scans.bag", "lab:1"],
    }
    assert trained_names(datamodule) == {"lab", "hall-5scans-sensoros0-64",
                                         "road-3scans-seed7-sensoros2-128"}


@pytest.fixture(scope="module")
def run_checkpoint(tmp_path_factory):
    """A tiny lab3-range colorizer saved as a run's checkpoint that trained on lab scan 0."""
    path = colorize_checkpoint(tmp_path_factory.mktemp("cal") / "run.ckpt", seed=5,
                               spec="lab3-range")
    ckpt = torch.load(path, weights_only=False)
    ckpt["datamodule_hyper_parameters"] = {"sources": [str(shared_path(LAB))],
                                           "holdout": ["os0-128-lab-2scans:1"]}
    torch.save(ckpt, path)
    return path


def test_calibration_on_a_real_recording_it_never_saw(run_checkpoint, tmp_path, capsys):
    """On the city bag: gains in [0, 1], the written network's colours are the gains times
    the original's, and its chroma L1 there is no worse than before (the fit's own data)."""
    script = tool("calibrate_chroma")
    city = str(shared_path(CITY))
    out = tmp_path / "calibrated.ckpt"
    assert script.main([str(run_checkpoint), str(out), "--on", city]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    plain, _, _ = load_checkpoint(run_checkpoint)
    gained, info, _ = load_checkpoint(out)
    fit = info["calibration"]
    gains = fit["gains"]
    assert fit["recordings"] == ["os1-128-city-3scans.bag"] and fit["pixels"] > 100_000
    assert info["net"]["init_args"]["chroma_gain"] == gains
    assert all(0.0 <= g <= 1.0 for g in gains)
    assert all(a <= b + 1e-6 for a, b in zip(fit["l1_after"], fit["l1_before"], strict=True))
    frame = open_recording(city)[2]
    pc = pseudo_colour(frame, resolve_spec("lab3-range"))
    with torch.no_grad():
        y, z = plain.eval()(pc.net_input[None]), gained.eval()(pc.net_input[None])
    for c in range(2):
        assert torch.allclose(z[:, c], gains[c] * y[:, c], atol=1e-6)
    l1 = float(((z[0] - pc.chroma).abs()[:, pc.valid]).mean() * AB_UNIT)
    before = float(((y[0] - pc.chroma).abs()[:, pc.valid]).mean() * AB_UNIT)
    assert l1 <= before + 1e-3


def test_calibration_refuses_a_training_recording_and_a_second_fit(run_checkpoint, tmp_path,
                                                                    capsys):
    script = tool("calibrate_chroma")
    out = tmp_path / "never.ckpt"
    assert script.main([str(run_checkpoint), str(out), "--on", str(shared_path(LAB))]) == 2
    message = capsys.readouterr().err.strip()
    assert "\n" not in message and "never trained on" in message and not out.exists()
    once = tmp_path / "once.ckpt"
    assert script.main([str(run_checkpoint), str(once), "--on", str(shared_path(CITY))]) == 0
    capsys.readouterr()
    assert script.main([str(once), str(out), "--on", str(shared_path(CITY))]) == 2
    assert "without chroma gains" in capsys.readouterr().err and not out.exists()


def test_fit_mixes_is_the_grid_minimiser_and_picks_the_better_predictor():
    """A channel the rule predicts and the network does not takes the rule; one the network
    predicts keeps it; each pair is the least-L1 point of the grid in w, with the exact g."""
    rng = np.random.default_rng(7)
    rule = rng.uniform(-0.45, 0.45, 4000)
    net = rng.uniform(-0.45, 0.45, 4000)
    pred = np.stack([net, 0.3 * net + rng.normal(0, 0.2, 4000)])  # a: the network's own
    target = np.stack([net + rng.laplace(0, 0.05, 4000), rule + rng.laplace(0, 0.05, 4000)])
    gains, weights = fit_mixes(pred, target, rule)
    assert gains[0] > 0.8 and weights[0] < 0.1  # a: the network
    assert gains[1] < 0.1 and weights[1] > 0.8  # b: the rule
    for c in range(2):
        cost = np.abs(target[c] - gains[c] * pred[c] - weights[c] * rule).mean()
        for w in np.linspace(0, 1, MIX_STEPS + 1):
            mix = (1 - w) * pred[c] + w * rule
            for g in np.linspace(0, 1, 201):
                assert cost <= np.abs(target[c] - g * mix).mean() + 1e-9
    fitted = fit_gains(pred, target, rule)
    assert fitted["input_weight"] == weights and fitted["gains"] == gains
    assert all(a <= b + 1e-9 for a, b in zip(fitted["l1_after"], fitted["l1_before"],
                                              strict=True))


def test_colorizer_input_chroma_adds_the_input_rank_contrast():
    torch.manual_seed(0)
    plain = Colorizer.from_preset("tiny").eval()
    assert "input_chroma" not in plain.config
    mixed = Colorizer.from_preset("tiny", chroma_gain=[0.5, 0.0], input_chroma=[0.1, 0.4]).eval()
    mixed.load_state_dict(plain.state_dict())
    x = torch.rand(1, 1, 32, 64) * (1 - 1 / 64) + 1 / 64
    x[..., :3, :5] = 0  # no return: no contrast
    with torch.no_grad():
        y, z = plain(x), mixed(x)
    contrast = torch.where(x > 0, 2 * (x - 1 / 64) / (1 - 1 / 64) - 1, torch.zeros_like(x))
    assert torch.allclose(z[:, :1], 0.5 * y[:, :1] + 0.1 * contrast, atol=1e-6)
    assert torch.allclose(z[:, 1:], 0.4 * contrast, atol=1e-6)
    assert (z[..., :3, :5][:, 1] == 0).all()
    with pytest.raises(ValueError, match="input_chroma"):
        Colorizer.from_preset("tiny", input_chroma=[1.5, 0.0])


def test_mixed_calibration_on_a_real_recording(run_checkpoint, tmp_path, capsys):
    """--mix on the city bag (L = reflectivity there, so its input's rank IS the b target):
    b is taken from the input, the written network gives the fitted mix, and a network that
    sees luminance is refused in one sentence."""
    script = tool("calibrate_chroma")
    city = str(shared_path(CITY))
    out = tmp_path / "mixed.ckpt"
    assert script.main([str(run_checkpoint), str(out), "--mix", "--on", city]) == 0
    capsys.readouterr()
    plain, _, _ = load_checkpoint(run_checkpoint)
    mixed, info, _ = load_checkpoint(out)
    fit = info["calibration"]
    peak = 60.0 / AB_UNIT
    assert info["net"]["init_args"]["input_chroma"] == pytest.approx(
        [w * peak for w in fit["input_weight"]])
    assert fit["input_weight"][1] > 0.9 and fit["l1_after"][1] < 1.0  # b: the reflectivity rank
    frame = open_recording(city)[2]
    pc = pseudo_colour(frame, resolve_spec("lab3-range"))
    with torch.no_grad():
        y, z = plain.eval()(pc.net_input[None]), mixed.eval()(pc.net_input[None])
    contrast = input_contrast(pc.net_input[None])[:, 0]
    weights = info["net"]["init_args"]["input_chroma"]
    for c in range(2):
        want = fit["gains"][c] * y[:, c] + weights[c] * contrast
        assert torch.allclose(z[:, c], want, atol=1e-5)
    lum = colorize_checkpoint(tmp_path / "lum.ckpt", seed=2, spec="lab2")
    ckpt = torch.load(lum, weights_only=False)
    ckpt["datamodule_hyper_parameters"] = {"sources": [str(shared_path(LAB))]}
    torch.save(ckpt, lum)
    assert script.main([str(lum), str(tmp_path / "no.ckpt"), "--mix", "--on", city]) == 2
    message = capsys.readouterr().err.strip()
    assert "\n" not in message and "sees ranks" in message


def _ratio(pred, target, rule, a, b):
    return np.abs(target - a * pred - b * rule).mean() / np.abs(target).mean()


def test_worst_case_fit_keeps_grey_where_one_recording_contradicts_the_rule():
    """Channel a follows the rule on a large recording and runs against it on a small one:
    the pooled fit takes the rule, the worst-case fit stays grey. Channel b follows the rule
    on both: both fits take it. The worst-case pair is the grid's minimax, ties to grey."""
    rng = np.random.default_rng(3)
    sizes, signs = (6000, 1500), (1.0, -1.0)
    rules = [rng.uniform(-0.45, 0.45, n) for n in sizes]
    preds = [rng.normal(0, 0.2, (2, n)) for n in sizes]  # a network that knows nothing
    targets = [np.stack([s * r + rng.laplace(0, 0.1, r.size), r + rng.laplace(0, 0.05, r.size)])
               for s, r in zip(signs, rules, strict=True)]
    _, pooled = fit_mixes(np.concatenate(preds, axis=1), np.concatenate(targets, axis=1),
                          np.concatenate(rules))
    gains, weights, worst = fit_worst_case(preds, targets, rules)
    assert pooled[0] > 0.2 and gains[0] == 0.0 and weights[0] == 0.0 and worst[0] == 1.0
    assert pooled[1] > 0.8 and weights[1] > 0.8
    steps = np.arange(MIX_STEPS + 1) / MIX_STEPS
    for c in range(2):
        for a in steps:
            for b in steps[steps <= 1 - a + 1e-9]:
                other = max(_ratio(p[c], t[c], r, a, b)
                            for p, t, r in zip(preds, targets, rules, strict=True))
                assert worst[c] <= other + 1e-9
    alone, no_rule, _ = fit_worst_case(preds, targets)  # gains alone: no rule term
    assert no_rule == [0.0, 0.0] and all(0.0 <= g <= 1.0 for g in alone)


def test_worst_case_calibration_on_two_real_recordings(run_checkpoint, tmp_path, capsys):
    """--objective worst on the city bag and the OS0-32 pcap: the record keeps each
    recording's L1 and the worst ratio over grey, which is no larger than the pooled fit's
    worst recording (both recomputed here from the network's own predictions)."""
    script = tool("calibrate_chroma")
    on = {"os1-128-city-3scans.bag": shared_path(CITY),
          "OS-0-32-U1_v2.2.0_1024x10.pcap": shared_path(OS0_32)}
    fits = {}
    for objective in ("pooled", "worst"):
        out = tmp_path / f"{objective}.ckpt"
        assert script.main([str(run_checkpoint), str(out), "--mix", "--objective", objective,
                            "--on", *map(str, on.values())]) == 0
        fits[objective] = load_checkpoint(out)[1]["calibration"]
    assert "worst recording's L1 over grey" in capsys.readouterr().out
    assert fits["worst"]["objective"] == "worst" and fits["pooled"]["objective"] == "pooled"
    assert set(fits["worst"]["recording_l1"]) == set(on)
    net = load_checkpoint(run_checkpoint)[0].eval()
    spec, peak = resolve_spec("lab3-range"), 60.0 / AB_UNIT
    seen = {name: predictions(net, spec, iter(open_recording(path))) for name, path in on.items()}
    for c in range(2):
        worst = {}
        for objective, fit in fits.items():
            a, b = fit["gains"][c], fit["input_weight"][c]
            worst[objective] = max(_ratio(p[c], t[c], peak * r, a, b) for p, t, r in seen.values())
        assert fits["worst"]["worst_ratio"][c] == pytest.approx(worst["worst"], rel=1e-4)
        assert worst["worst"] <= worst["pooled"] + 1e-6
        for name, (p, t, r) in seen.items():
            l1 = np.abs(t[c] - fits["worst"]["gains"][c] * p[c]
                        - fits["worst"]["input_weight"][c] * peak * r).mean() * AB_UNIT
            assert fits["worst"]["recording_l1"][name][c] == pytest.approx(l1, rel=1e-4)
