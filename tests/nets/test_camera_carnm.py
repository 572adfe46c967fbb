"""The published CARN-M DIV2K weights: renamed into CARNM (every published tensor has its place,
none is missing), published photo gains, the lidar PSNR docs/model_zoo.md states, and every SR
consumer (sr_quality, eval/odometry model sets, `lidarenh export`, the Sampler) taking the .pth
file."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.nets.carn import CARNM, PUBLISHED_CARNM, published_carnm_state
from lidarenh.nets.paper_domain import CameraCARNM, robust_peak
from tests.conftest import WEIGHTS, shared_path, tool

CARN_PTH = "carn_m-div2k.pth"
LAB = "bags/os0-128-lab-2scans"
CITY = "bags/os1-128-city-3scans.bag"


@pytest.fixture(scope="module")
def carn_path():
    return shared_path(CARN_PTH, WEIGHTS)


def test_published_weights_load_strictly_every_tensor_used(carn_path):
    state = torch.load(carn_path, map_location="cpu", weights_only=True)
    assert len(state) == 58 and sum(v.numel() for v in state.values()) == 414_811
    net, info, kind = load_checkpoint(carn_path, expected_kind="sr", scale=2)
    assert kind == "sr" and isinstance(net, CameraCARNM) and not net.training
    assert isinstance(net.carn, CARNM) and (info["channel"], info["scale"]) == ("signal", 2)
    loaded = net.carn.state_dict()
    renamed = published_carnm_state(state)  # 54 renamed; the 4 mean-shift tensors -> mean_shift
    assert set(loaded) == set(renamed) and len(renamed) == 54
    assert sum(v.numel() for v in loaded.values()) == 414_811 - 2 * (9 + 3)
    assert net.carn.mean.flatten().tolist() == pytest.approx(PUBLISHED_CARNM["mean_shift"])
    published = {id(v) for v in state.values()}
    for key, value in renamed.items():  # each network tensor is one published tensor, unchanged
        assert id(value) in published and torch.equal(loaded[key], value), key
    assert torch.equal(loaded["entry.weight"], state["entry.weight"])
    assert torch.equal(loaded["body.units.2.units.0.body.2.weight"], state["b3.b1.body.4.weight"])
    assert torch.equal(loaded["upsample.x4.body.2.0.bias"], state["upsample.up4.body.3.bias"])


def test_the_remap_refuses_a_key_left_over_missing_or_a_foreign_mean(carn_path):
    state = torch.load(carn_path, map_location="cpu", weights_only=True)
    with pytest.raises(ValueError, match=r"'b4\.c1\.body\.0\.weight' has no place"):
        published_carnm_state({**state, "b4.c1.body.0.weight": state["b1.c1.body.0.weight"]})
    with pytest.raises(ValueError, match=r"'upsample\.x3\.body\.0\.0\.bias' has no published"):
        published_carnm_state({k: v for k, v in state.items() if k != "upsample.up3.body.0.bias"})
    shifted = {**state, "add_mean.shifter.bias": state["add_mean.shifter.bias"] + 0.01}
    with pytest.raises(ValueError, match="add_mean"):
        published_carnm_state(shifted)


@pytest.mark.slow
def test_photo_gains_match_the_published_ones(carn_path):
    check = tool("studies.camera_sr_check")
    net = check.load_reference_net(carn_path)
    photos = shared_path("photos")
    torch.set_num_threads(min(2, torch.get_num_threads()))
    for name, published in check.PUBLISHED_GAIN_DB.items():
        sr, bicubic = check.photo_scores(net, photos / f"{name}.png")
        assert abs((sr - bicubic) - published) <= check.TOLERANCE_DB, (name, sr - bicubic)


def test_robust_peak_is_numpys_percentile_of_valid_pixels():
    gen = torch.Generator().manual_seed(0)
    x = torch.rand(3, 1, 17, 40, generator=gen) * 500
    x[x < 200] = 0  # no return
    x[2] = 0  # an image without returns maps with peak 1
    peak = robust_peak(x, 99.0).flatten()
    for i in range(2):
        values = x[i].flatten().numpy()
        assert peak[i].item() == pytest.approx(np.percentile(values[values > 0], 99.0), rel=1e-5)
    assert peak[2].item() == 1.0


@pytest.mark.slow
def test_camera_carnm_is_the_8bit_paper_domain_per_image(carn_path):
    """Sensor units in, sensor units out; the 8-bit mapping is per image, so scaling a scan
    scales its output, and the network sees the image as grey RGB."""
    net, _, _ = load_checkpoint(carn_path)
    from lidarenh.io.sources import open_recording

    frame = open_recording(shared_path(LAB))[1]
    signal = torch.from_numpy(frame.channel("signal"))[None, None, :32, :128]  # photon counts
    linear = CameraCARNM("linear", 1.0)
    linear.carn.load_state_dict(net.carn.state_dict())
    with torch.inference_mode():
        out = linear(signal)
        doubled = linear(2 * signal)
        grey = (signal / robust_peak(signal, 99.0)).clamp(0, 1) ** (1 / 1.5)
        rgb = linear.carn(grey.expand(-1, 3, -1, -1), 2).clamp(0, 1)
    assert out.shape == (1, 1, 64, 256)
    assert torch.allclose(doubled, 2 * out, rtol=1e-4, atol=1e-3)
    spread = (rgb.max(1).values - rgb.min(1).values).mean()
    assert spread < 0.02  # a grey input stays (nearly) grey: back to grey loses little
    assert (out > 0).float().mean() > 0.5


@pytest.mark.slow
def test_sr_quality_on_a_real_lab_scan_is_the_figure_the_model_zoo_states(carn_path, capsys):
    """docs/model_zoo.md (camera-carn-m-x2): lab scan 1, signal x2, 19.29 dB (bicubic 20.39),
    measured with the reference-layout copy that the CARNM remap replaced."""
    rc = tool("sr_quality").main([str(carn_path), f"{shared_path(LAB)}:1"])
    out = capsys.readouterr().out
    assert rc == 0, out
    rows = [line.split() for line in out.splitlines() if line.startswith("os0-128-lab-2scans:1")]
    psnr = {r[1]: float(r[2]) for r in rows}
    assert set(psnr) == {"sr", "bicubic", "nearest"}
    assert (psnr["sr"], psnr["bicubic"]) == (19.29, 20.39)


@pytest.mark.slow
def test_export_onnx_parity_and_the_sampler(carn_path, tmp_path):
    from lidarenh.cli import main
    from lidarenh.io.sources import open_recording
    from lidarenh.sampling.sampler import Sampler

    lab = shared_path(LAB)
    out = tmp_path / "carn-onnx"
    assert main(["export", str(carn_path), "--format", "onnx", "--out", str(out),
                 "--check-on", str(lab), "--scan", "1"]) == 0
    card = json.loads((out / "model.json").read_text())
    assert card["kind"] == "sr" and card["channel"] == "signal" and card["scale"] == 2
    assert card["parity"]["max_abs_diff"] <= 1e-4
    frames = [open_recording(lab)[i] for i in range(2)]
    by_ckpt = Sampler.from_checkpoints(carn_path, combo="comb_0")
    by_onnx = Sampler.from_exported(out, combo="comb_0")
    for frame in frames:
        a, b = by_ckpt(frame), by_onnx(frame)
        assert by_ckpt.last.counts.get("sig_2r", 0) > 0
        assert len(np.intersect1d(a, b)) >= 0.95 * max(len(a), len(b))


@pytest.mark.slow
def test_odometry_model_set_with_the_weights(carn_path, tmp_path):
    city = shared_path(CITY)
    out = tmp_path / "res"
    rc = tool("odometry").cli_main([
        f"--recordings=[{{path: {city}, name: city, signal_channel: reflectivity}}]",
        f"--out={out}", "--prior_work=[]", "--baselines=[voxel]",
        "--combos={comb_0: [rng, sig, sig_2r]}",
        f"--models=[{{name: carn_m_div2k, sr: [{carn_path}]}}]",
    ])
    assert rc == 0
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    camera = [r for r in rows if r["model"] == "carn_m_div2k" and r["method"] == "comb_0"]
    assert camera and camera[0]["points_per_kind"]["sig_2r"] > 0
    assert np.isfinite(camera[0]["ape_trans_rmse"])


@pytest.mark.parametrize("command", ["sr_quality", "export", "odometry"])
def test_photo_wrong_kind_and_truncated_files_are_one_sentence_exit_2(command, tmp_path, capsys):
    photo = shared_path("photos/chelsea.png")
    aliked = shared_path("aliked-n16.pth", WEIGHTS)
    truncated = tmp_path / "carn_m-truncated.pth"
    truncated.write_bytes(shared_path(CARN_PTH, WEIGHTS).read_bytes()[:200_000])
    lab = shared_path(LAB)
    expected = {photo: "PNG image", aliked: "bare weights of another network",
                truncated: "unreadable file"}
    for path, why in expected.items():
        if command == "sr_quality":
            rc = tool("sr_quality").main([str(path), f"{lab}:1"])
        elif command == "export":
            from lidarenh.cli import main

            rc = main(["export", str(path), "--format", "onnx", "--out", str(tmp_path / "x")])
        else:
            rc = tool("odometry").cli_main([
                f"--recordings=[{{path: {lab}}}]", f"--out={tmp_path / 'r'}",
                f"--models=[{{name: m, sr: [{path}]}}]"])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1, (command, path, err)
        assert str(path) in err[0] and why in err[0] and "Traceback" not in err[0]
