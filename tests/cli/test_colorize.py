"""`lidarenh colorize`: colour PNGs from a real checkpoint and real scans; bad input -> exit 2."""

from __future__ import annotations

from dataclasses import asdict

import cv2
import numpy as np
import pytest

from lidarenh.cli import main
from lidarenh.preprocess.colour import SPECS
from tests.conftest import shared_path, tool

LAB = "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf"
CITY = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf"


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A colorization checkpoint from one real training step on the lab and city scans."""
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    root = tmp_path_factory.mktemp("colorize_cli")
    store = prepare_store([open_ouster(shared_path(LAB)), open_ouster(shared_path(CITY))],
                          root / "store", progress=False)
    module = tool("train_colorize")
    module.cli_main([
        "fit", "--seed_everything=0", "--trainer.accelerator=cpu", "--trainer.logger=false",
        "--trainer.enable_progress_bar=false", "--trainer.enable_model_summary=false",
        f"--trainer.default_root_dir={root}", "--trainer.max_epochs=1",
        "--trainer.limit_train_batches=1", "--trainer.limit_val_batches=0",
        "--model.net=lidarenh.nets.colorizer.Colorizer", "--model.net.widths=[8,16,32,32]",
        "--model.net.blocks=[1,1,1,1]", "--model.net.stem=8",
        f"--data.sources=[{store}]", "--data.val_fraction=0", "--data.crop=[32,128]",
        "--data.batch_size=2", "--data.num_workers=0", "--data.crops_per_scan=1",
    ])
    return next(root.rglob("*.ckpt"))


def test_colour_pngs_of_a_recording(checkpoint, tmp_path):
    rc = main(["colorize", str(checkpoint), str(shared_path(LAB)), "--out", str(tmp_path),
               "--scan", "1", "--side-by-side"])
    assert rc == 0
    colour = cv2.imread(str(tmp_path / "OS-0-128_v3_00001_colour.png"))
    panel = cv2.imread(str(tmp_path / "OS-0-128_v3_00001_panel.png"))
    assert colour.shape == (128, 1024, 3) and panel.shape == (128, 3 * 1024, 3)
    assert colour.any() and (tmp_path / "colorize.json").is_file()


@pytest.mark.slow
def test_city_scan_without_signal_and_sr_npy(checkpoint, tmp_path):
    assert main(["colorize", str(checkpoint), str(shared_path(CITY)), "--out",
                 str(tmp_path / "city"), "--scan", "0"]) == 0
    city = cv2.imread(str(tmp_path / "city" / "OS-1-128_v2_00000_colour.png"))
    assert city.shape == (128, 1024, 3)
    # An SR output: a (2H, 2W) float32 signal image in sensor units, as `lidarenh upsample` writes.
    from lidarenh.io.ouster.pcap_osf import open_ouster

    signal = open_ouster(shared_path(LAB))[1].signal
    big = np.repeat(np.repeat(signal, 2, 0), 2, 1).astype(np.float32)
    np.save(tmp_path / "lab_00001_signal_x2.npy", big)
    assert main(["colorize", str(checkpoint), str(tmp_path / "lab_00001_signal_x2.npy"),
                 "--out", str(tmp_path / "sr")]) == 0
    out = cv2.imread(str(tmp_path / "sr" / "lab_00001_signal_x2_colour.png"))
    assert out.shape == (256, 2048, 3)


def test_bad_input_is_one_sentence_and_exit_2(checkpoint, tmp_path, capsys):
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint at all")
    cases = [
        [str(tmp_path / "missing.ckpt"), str(shared_path(LAB))],
        [str(junk), str(shared_path(LAB))],
        [str(checkpoint), str(tmp_path / "missing.bag")],
        [str(checkpoint), str(shared_path(LAB)), "--scan", "7"],
    ]
    for case in cases:
        capsys.readouterr()
        assert main(["colorize", *case, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("lidarenh colorize: error:") and "\n" not in err
        assert "Traceback" not in err


def test_auto_exposure_checkpoint_gets_its_own_luminance(checkpoint, tmp_path):
    """A checkpoint of an auto-exposure spec (lab2-auto) is fed L as that spec makes it, not
    the paper's preprocessing: the written colours keep that L."""
    import torch

    from lidarenh.io.ouster.pcap_osf import open_ouster
    from lidarenh.preprocess.colour import luminance_image

    ckpt = torch.load(checkpoint, map_location="cpu", weights_only=False)
    ckpt["lidarenh"]["spec"] = asdict(SPECS["lab2-auto"])
    auto_ckpt = tmp_path / "auto.ckpt"
    torch.save(ckpt, auto_ckpt)
    out = tmp_path / "out"
    assert main(["colorize", str(auto_ckpt), str(shared_path(LAB)), "--out", str(out),
                 "--scan", "1"]) == 0
    bgr = cv2.imread(str(out / "OS-0-128_v3_00001_colour.png")).astype(np.float32) / 255
    out_l = cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB)[..., 0]  # 0..100
    frame = open_ouster(shared_path(LAB))[1]
    valid = frame.valid
    auto = 100 * luminance_image(frame.signal, valid, "lab2-auto")
    paper = 100 * luminance_image(frame.signal, valid, "lab2")
    off_auto = np.abs(out_l - auto)[valid].mean()
    off_paper = np.abs(out_l - paper)[valid].mean()
    assert off_auto < 3.0 and off_paper > 3 * off_auto, (off_auto, off_paper)
