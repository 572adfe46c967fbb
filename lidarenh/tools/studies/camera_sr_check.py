"""Check the camera-pretrained CARN-M against its published behaviour on camera photos.

    python eval/studies/camera_sr_check.py [--weights ../shared/weights/carn_m-div2k.pth] \\
        [--photos ../shared/data/photos]

Each photo is degraded the way DIV2K's LR images were made (antialiased bicubic downscaling
x2, PIL's ``Image.resize(BICUBIC)``, which filters like MATLAB's imresize), then upsampled x2
by the network (:class:`lidarenh.nets.carn.CARNM` holding the published weights, output
rounded to 8 bits as the reference code saves it) and by PIL bicubic. PSNR is on the BT.601
luma Y (16..235) with ``scale`` pixels cropped from each border, as the reference code's
evaluation does. Measured with the reference code and these weights (issue 13), the gains over
bicubic are astronaut +4.47 dB, chelsea +1.85, coffee +3.53; a gain more than 0.1 dB away exits 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

from lidarenh.checkpoint import load_checkpoint
from lidarenh.errors import LidarEnhError, fail

ROOT = Path(__file__).resolve().parents[3]
WEIGHTS = ROOT / ".." / "shared" / "weights" / "carn_m-div2k.pth"
PHOTOS = ROOT / ".." / "shared" / "data" / "photos"
PUBLISHED_GAIN_DB = {"astronaut": 4.47, "chelsea": 1.85, "coffee": 3.53}
TOLERANCE_DB = 0.1
SCALE = 2


def luma_y(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) 0..255 RGB -> (H, W) float64 BT.601 Y in 16..235 (the usual SR convention)."""
    rgb = rgb.astype(np.float64)
    return 16.0 + (65.481 * rgb[..., 0] + 128.553 * rgb[..., 1] + 24.966 * rgb[..., 2]) / 255.0


def psnr_y(hr: np.ndarray, sr: np.ndarray, border: int = SCALE) -> float:
    """PSNR in dB (peak 255) of Y between two (H, W, 3) 0..255 images, `border` px cropped."""
    a, b = luma_y(hr), luma_y(sr)
    if border:
        a, b = a[border:-border, border:-border], b[border:-border, border:-border]
    return float(10.0 * np.log10(255.0**2 / np.mean((a - b) ** 2)))


def load_reference_net(weights: str | Path):
    """The published CARN-M, loaded strictly (every tensor used) through load_checkpoint."""
    net, info, _ = load_checkpoint(weights, expected_kind="sr")
    if info.get("net", {}).get("class_path") != "lidarenh.nets.paper_domain.CameraCARNM":
        raise fail(weights, "the CARN-M DIV2K weights (carn_m-div2k.pth)", "another SR model")
    return net.carn.eval()


def photo_scores(net, photo: Path) -> tuple[float, float]:
    """(PSNR of CARN-M, PSNR of bicubic) on `photo` degraded x2 as DIV2K was."""
    from PIL import Image

    try:
        hr = Image.open(photo).convert("RGB")
    except OSError:
        raise fail(photo, "a photo PIL can read", "an unreadable file") from None
    w, h = hr.size
    hr = hr.crop((0, 0, w - w % SCALE, h - h % SCALE))  # sides divisible by the scale
    w, h = hr.size
    lr = hr.resize((w // SCALE, h // SCALE), Image.BICUBIC)  # antialiased, as DIV2K's LR
    bicubic = np.asarray(lr.resize((w, h), Image.BICUBIC))
    x = torch.from_numpy(np.asarray(lr, np.float32) / 255.0).permute(2, 0, 1)[None]
    with torch.inference_mode():
        sr = net(x, SCALE)[0].clamp(0, 1).permute(1, 2, 0).numpy()  # (H, W, 3) in [0, 1]
    sr8 = np.rint(sr * 255.0)  # the reference saves 8-bit images
    hr_array = np.asarray(hr)
    return psnr_y(hr_array, sr8), psnr_y(hr_array, bicubic)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--weights", default=str(WEIGHTS))
    parser.add_argument("--photos", default=str(PHOTOS))
    args = parser.parse_args(argv)
    torch.set_num_threads(min(2, torch.get_num_threads()))
    try:
        net = load_reference_net(args.weights)
        scores = {name: photo_scores(net, Path(args.photos) / f"{name}.png")
                  for name in PUBLISHED_GAIN_DB}
    except LidarEnhError as exc:
        print(f"camera_sr_check: error: {exc}", file=sys.stderr)
        return 2
    print(f"CARN-M DIV2K x2, PSNR on Y (border {SCALE} px) over PIL bicubic")
    print(f"{'photo':10} {'CARN-M dB':>9} {'bicubic dB':>10} {'gain':>6} {'published':>9}")
    worst = 0.0
    for name, (sr, bic) in scores.items():
        gain, published = sr - bic, PUBLISHED_GAIN_DB[name]
        worst = max(worst, abs(gain - published))
        print(f"{name:10} {sr:9.2f} {bic:10.2f} {gain:+6.2f} {published:+9.2f}")
    ok = worst <= TOLERANCE_DB
    print(f"largest difference from the published gains: {worst:.3f} dB "
          f"({'within' if ok else 'OUTSIDE'} {TOLERANCE_DB} dB)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
