"""Colour spec version 3 (lab3-range) on real scans: the network sees range-corrected signal
ranks (of reflectivity as it is where L is reflectivity), the same for any signal gain; the
colorizer in the sampler, `lidarenh colorize` and the training batches all feed it that input;
an exported graph refuses it in one sentence; lab2 stays what it was."""

from __future__ import annotations

import dataclasses
from dataclasses import asdict

import numpy as np
import pytest
import torch

from lidarenh.data.colour_pairs import ColourPairs, LuminanceAugment
from lidarenh.data.store import PreparedStore, ScanRef, prepare_store
from lidarenh.errors import LidarEnhError
from lidarenh.io.sources import open_recording
from lidarenh.nets.colorizer import Colorizer
from lidarenh.preprocess.colour import SPECS, ColourSpec, pseudo_colour, rank_contrast
from lidarenh.preprocess.colour_input import RANK_FLOOR, luminance_ranks, range_rank
from tests.conftest import shared_path
from tests.export.models import save_checkpoint

LAB = "bags/os0-128-lab-2scans"
CITY = "bags/os1-128-city-3scans.bag"  # no signal: L is reflectivity
SPEC = SPECS["lab3-range"]


@pytest.fixture(scope="module")
def lab_frame():
    return open_recording(str(shared_path(LAB)))[1]


def _expected(values, rng, valid, r0):
    corrected = values * (np.maximum(rng, r0) ** 2 if r0 is not None else 1.0)
    share = (rank_contrast(corrected.astype(np.float32), valid) + 1) / 2
    return np.where(valid, RANK_FLOOR + (1 - RANK_FLOOR) * share, 0)


def test_network_sees_ranks_of_signal_times_near_field_range_squared(lab_frame):
    pc = pseudo_colour(lab_frame, SPEC)
    valid = pc.valid.numpy()
    seen = pc.net_input[0].numpy()
    signal, rng = np.asarray(lab_frame.signal, np.float32), np.asarray(lab_frame.range)
    assert np.allclose(seen, _expected(signal, rng, valid, 5.0), atol=1e-6)
    assert seen[valid].min() == pytest.approx(RANK_FLOOR) and seen[valid].max() == 1.0
    assert (seen[~valid] == 0).all()
    # the correction matters here (ranges 0.7-3.2 m straddle 5 m only at the far end)...
    assert not np.allclose(seen, _expected(signal, rng, valid, None), atol=0.01)
    # ...and no gain of the sensor changes the input
    brighter = dataclasses.replace(lab_frame, signal=signal * 3.7)
    assert np.allclose(pseudo_colour(brighter, SPEC).net_input[0].numpy(), seen, atol=1e-6)
    assert torch.equal(pseudo_colour(lab_frame, SPECS["lab2"]).net_input, pc.luminance)


def test_fallback_reflectivity_is_ranked_as_it_is():
    frame = open_recording(str(shared_path(CITY)))[2]
    pc = pseudo_colour(frame, SPEC)
    assert pc.luminance_channel == "reflectivity"
    valid = pc.valid.numpy()
    refl = np.asarray(frame.reflectivity, np.float32)
    assert np.allclose(pc.net_input[0].numpy(), _expected(refl, None, valid, None), atol=1e-6)


def test_spec_checks_and_only_the_current_version():
    with pytest.raises(ValueError, match="net_input"):
        ColourSpec(net_input="near_ir")
    with pytest.raises(ValueError, match="expected version 5, found 2 .*convert-spec"):
        ColourSpec(**{**asdict(SPECS["lab2"]), "version": 2})  # older: colour_convert's job


def _colorizer_checkpoint(path):
    torch.manual_seed(0)
    net = Colorizer.from_preset("tiny").eval()
    from lidarenh.checkpoint import inference_spec

    info = inference_spec("colorize", net, "net.", spec=asdict(SPEC), mean_chroma=[0.0, 0.0],
                          phases=[{"name": "generator", "epochs": 1}])
    return net, save_checkpoint(net, info, path)


def test_sampler_colorizer_feeds_the_ranks(lab_frame, tmp_path):
    from lidarenh.preprocess.colour import compose_rgb
    from lidarenh.sampling.enhance import Enhancer, load_colorizer

    net, ckpt = _colorizer_checkpoint(tmp_path / "v3.ckpt")
    model = load_colorizer(ckpt)
    assert model.needs_range
    image = Enhancer(colorizer=model)(lab_frame, ["sig", "sig_c"])
    signal = np.asarray(lab_frame.signal, np.float32)
    ranks = range_rank(signal, lab_frame.range, lab_frame.range > 0, 5.0)
    lum = torch.from_numpy(image["sig"].astype(np.float32) / 255)[None, None]
    with torch.no_grad():
        rgb = compose_rgb(lum, net(torch.from_numpy(ranks)[None, None]))[0]
    expected = np.rint(rgb.permute(1, 2, 0).numpy() * 255).astype(np.uint8)
    expected[image["sig"] == 0] = 0
    assert np.abs(image["sig_c"].astype(int) - expected).max() <= 1
    with pytest.raises(LidarEnhError, match="v3.ckpt: expected the scan's signal and range"):
        model(image["sig"])


def test_training_batches_carry_the_network_input(tmp_path):
    prepare_store([open_recording(str(shared_path(LAB)))], tmp_path / "store", progress=False)
    store = PreparedStore(tmp_path / "store")
    rec = store.recordings[0]
    pairs = ColourPairs([store], [(0, ScanRef(rec.id, 1))], "lab3-range", crop=(32, 256))
    torch.manual_seed(0)
    item = pairs[0]
    seen, mask = item["net_input"], item["mask"]
    assert seen.shape == item["luminance"].shape == (1, 32, 256)
    assert (seen[~mask] == 0).all() and (seen[mask] >= RANK_FLOOR).all()
    assert "net_input" not in ColourPairs([store], [(0, ScanRef(rec.id, 1))], "lab2")[0]
    # luminance ranks: of the L the crop gets, after its augmentation (as the network saw them)
    ranked = ColourPairs([store], [(0, ScanRef(rec.id, 1))], "lab2-rank", crop=(32, 256),
                         augment=LuminanceAugment(gain=(0.5, 2.0)))
    item = ranked[0]
    expected = luminance_ranks(item["luminance"][0].numpy())
    assert np.array_equal(item["net_input"][0].numpy(), expected) and expected.max() == 1.0


def test_lidarenh_colorize_feeds_the_ranks_and_refuses_images_without_range(tmp_path, capsys):
    import cv2

    from lidarenh.cli import main

    _, ckpt = _colorizer_checkpoint(tmp_path / "v3.ckpt")
    assert main(["colorize", str(ckpt), str(shared_path(LAB)), "--out", str(tmp_path / "c"),
                 "--scan", "1"]) == 0
    colour = cv2.imread(str(next((tmp_path / "c").glob("*_colour.png"))))
    assert colour.shape == (128, 1024, 3) and colour.any()
    np.save(tmp_path / "img.npy", np.ones((32, 64), np.float32))
    capsys.readouterr()
    assert main(["colorize", str(ckpt), str(tmp_path / "img.npy"), "--out",
                 str(tmp_path / "n")]) == 2
    err = capsys.readouterr().err.strip()
    assert "expected a scan with range" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "n").exists()
