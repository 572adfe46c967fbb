"""`lidarenh view PATH --scan N --out img.png`: one scan's four channels as a labelled PNG.

The channels (range, signal, near-IR, reflectivity) are stacked top to bottom, each under a
label band naming it and the values its grey scale spans. Each channel is scaled on its own,
robustly: the 1st..99th percentile of the pixels with a return maps to 1..255, pixels without
a return are black. Values are shown on a log scale (log1p, taken before the percentiles):
range indoors and the photometric channels span orders of magnitude. A channel the
recording lacks is a grey panel labelled "absent". Rows are repeated so that every panel is at
least 128 pixels tall (a 32-beam scan is otherwise a sliver).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from lidarenh.cli.info import add_source_arguments, open_from_args
from lidarenh.errors import LidarEnhError
from lidarenh.io.atomic import AtomicOutput
from lidarenh.io.frame import CHANNELS, LidarFrame

LABEL_HEIGHT = 22
MIN_PANEL_HEIGHT = 128
ABSENT_GREY = 72
UNITS = {"range": "m", "signal": "", "near_ir": "", "reflectivity": ""}
LOG_SCALED = ("range", "signal", "near_ir", "reflectivity")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", help="bag, ROS2 bag folder, .pcap/.osf, or folder of clouds")
    parser.add_argument("--scan", type=int, default=0, help="scan number, 0-based (default 0)")
    parser.add_argument("--out", required=True, help="PNG file to write")
    add_source_arguments(parser)


def run(args: argparse.Namespace) -> int:
    import cv2

    out = Path(args.out)
    if not out.parent.is_dir():
        raise LidarEnhError(f"{out}: expected an existing folder to write into, found no "
                            f"folder {out.parent}")
    rec = open_from_args(args)
    if not 0 <= args.scan < len(rec):
        raise LidarEnhError(f"{args.path}: expected a scan number in 0..{len(rec) - 1}, "
                            f"found {args.scan}")
    image = render_frame(rec[args.scan])
    # written beside `out` and renamed onto it: a killed run leaves the previous PNG whole
    with AtomicOutput(out, overwrite=True, what="PNG") as path:
        if not cv2.imwrite(str(path), image):
            raise LidarEnhError(f"{out}: expected a writable .png path, found it cannot be "
                                "written")
    print(f"wrote {out} ({image.shape[1]} x {image.shape[0]}, scan {args.scan} of {len(rec)})")
    return 0


def render_frame(frame: LidarFrame) -> np.ndarray:
    """(sum of panel heights, W) uint8 image: the four channels stacked, each labelled."""
    h, w = frame.shape
    repeat = max(1, -(-MIN_PANEL_HEIGHT // h))  # ceil
    valid = frame.valid
    panels = []
    for name in CHANNELS:
        image = getattr(frame, name)
        if image is None:
            body = np.full((h * repeat, w), ABSENT_GREY, dtype=np.uint8)
            label, centre = f"{name}: absent", "absent"
        else:
            log = name in LOG_SCALED
            shown = np.log1p(np.maximum(image, 0)) if log else image
            scaled, lo, hi = scale_to_8bit(shown, valid)
            if log:
                lo, hi = float(np.expm1(lo)), float(np.expm1(hi))
            body = np.repeat(scaled, repeat, axis=0)
            unit = f" {UNITS[name]}" if UNITS[name] else ""
            scale = ", log scale" if log else ""
            label, centre = f"{name}: {lo:.4g} .. {hi:.4g}{unit}{scale}", None
        panels.append(_label_band(label, w))
        if centre is not None:
            _put_text(body, centre, (w // 2 - 40, body.shape[0] // 2 + 8), scale=0.9, value=255)
        panels.append(body)
    return np.vstack(panels)


def scale_to_8bit(image: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Map the 1st..99th percentile of `image[valid]` to 0..255; invalid pixels -> 0.

    Returns the (H, W) uint8 image and the values that map to 0 and 255.
    """
    values = image[valid & np.isfinite(image)]
    if values.size == 0:
        return np.zeros(image.shape, dtype=np.uint8), 0.0, 0.0
    lo, hi = (float(v) for v in np.percentile(values, [1, 99]))
    span = hi - lo if hi > lo else 1.0
    scaled = np.clip((image.astype(np.float64) - lo) / span * 254.0 + 1.0, 1, 255)
    scaled[~valid] = 0
    return scaled.astype(np.uint8), lo, hi


def _label_band(text: str, width: int) -> np.ndarray:
    band = np.zeros((LABEL_HEIGHT, width), dtype=np.uint8)
    _put_text(band, text, (6, LABEL_HEIGHT - 6), scale=0.55, value=255)
    return band


def _put_text(image: np.ndarray, text: str, origin: tuple[int, int], scale: float,
              value: int) -> None:
    import cv2

    cv2.putText(image, text, origin, cv2.FONT_HERSHEY_SIMPLEX, scale, value, 1, cv2.LINE_AA)
