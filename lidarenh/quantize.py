"""int8 static quantization of an exported ONNX model, calibrated on real lidar frames.

``lidarenh export --quantize int8`` writes the float graph as usual, then:

1. gathers calibration inputs: network inputs made from frames of a recording (the
   ``--calibrate-on`` recording, else the parity recording, else the first readable source of
   the checkpoint's training data, else simulated scans), never the parity scan itself;
2. runs onnxruntime's ``quant_pre_process`` (shape inference, graph fusion) and
   ``quantize_static`` with MinMax calibration over those inputs: weights int8 per output
   channel, activations uint8 (U8S8, onnxruntime's CPU default), in QDQ form (quantize /
   dequantize pairs around float ops, which onnxruntime fuses into int8 kernels) or QOperator
   form (QLinearConv nodes);
3. measures the int8 graph against the float one on the held-out parity scan as PSNR (peak 1
   normalised unit, i.e. the data range of the normalised SR channel and of sRGB) and MAE,
   instead of the float export's 1e-4 bound, and refuses a model below ``min_psnr_db``.

The int8 graph keeps float32 input and output, so :mod:`lidarenh.runtime` and the sampler run
it unchanged. This module imports onnxruntime's quantization tools at the top: lidarenh.export
imports it only for an int8 export.
"""

from __future__ import annotations

import math
import re
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static
from onnxruntime.quantization.shape_inference import quant_pre_process

from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.frame import CHANNELS, LidarFrame
from lidarenh.io.images import ImageFolder, parse_image_source
from lidarenh.io.sources import open_recording
from lidarenh.runtime import run_backend
from lidarenh.sim import simulate_sequence

QUANT_FORMATS = ("qdq", "qoperator")
CALIBRATION_FRAMES = 8  # MinMax ranges settle within a few full 128 x 1024 scans
MIN_PSNR_DB = 30.0  # int8 against float, normalised units: below this nothing is written



@dataclass(frozen=True)
class Int8Settings:
    """How ``lidarenh export --quantize int8`` quantizes (plain values, written to the card).

    Attributes:
        calibrate_on: recordings whose frames calibrate the activation ranges, each ``PATH``
            or ``PATH:A-B`` (scans A..B only, e.g. a recording's training scans); several
            when the model meets several sensors / signal scales (a range outside the
            calibrated one is clipped). None: the parity recording, else the checkpoint's
            first readable training source, else simulated scans.
        frames: calibration frames per recording (evenly spread over its scans).
        quant_format: "qdq" or "qoperator".
        per_channel: per-output-channel weight scales.
        min_psnr_db: the least PSNR against the float model on the parity scan.
    """

    calibrate_on: tuple[str, ...] | None = None
    frames: int = CALIBRATION_FRAMES
    quant_format: str = "qdq"
    per_channel: bool = True
    min_psnr_db: float = MIN_PSNR_DB


def quantize_export(model_path: Path, settings: Int8Settings,
                    to_input: Callable[[LidarFrame], np.ndarray], parity_input: np.ndarray,
                    float_output: np.ndarray, *, what: str, check_on: str | Path | None,
                    scan: int, train_sources: Sequence | None) -> tuple[dict, dict]:
    """Replace the float ONNX graph at `model_path` by its int8 version, in place.

    Args:
        to_input: frame -> its (1, C, H, W) float32 network input.
        parity_input, float_output: the parity scan's input and the eager network's output.
        what: the checkpoint, for messages.
        check_on, scan: the parity recording and scan (never a calibration frame).
        train_sources: the checkpoint's training sources (a fallback calibration recording).

    Returns:
        (parity, quantization): PSNR / MAE / max |diff| of the int8 graph against the float
        output, and the card's ``quantization`` entry (settings, calibration, sizes).
    """
    sources = settings.calibrate_on or [check_on or first_readable_source(train_sources)]
    inputs, described = [], []
    for source in sources:
        same = check_on is not None and str(source) == str(check_on)
        frames, text = calibration_frames(source, settings.frames, scan if same else None)
        inputs += calibration_inputs(frames, to_input)
        described.append(text)
    described = "; ".join(described)
    float_path = model_path.with_name("model_float.onnx")
    model_path.rename(float_path)
    try:
        quantize_onnx(float_path, model_path, inputs, quant_format=settings.quant_format,
                      per_channel=settings.per_channel)
        float_bytes = float_path.stat().st_size
    finally:
        float_path.unlink()
    parity = int8_parity(float_output, run_backend("onnx", model_path, parity_input))
    check_int8_parity(parity, settings.min_psnr_db, what)
    quantization = {"dtype": "int8", "activations": "uint8", "weights": "int8",
                    "format": settings.quant_format, "per_channel": settings.per_channel,
                    "calibration": {"method": "minmax", "input": described,
                                    "frames": len(inputs)},
                    "bytes": model_path.stat().st_size, "float_bytes": float_bytes}
    parity = {**parity, "min_psnr_db": settings.min_psnr_db, "against": "float model (eager)"}
    return parity, quantization


def calibration_frames(source: str | Path | None, count: int,
                       exclude: int | None = None) -> tuple[list[LidarFrame], str]:
    """Up to `count` frames of `source` (``PATH`` or ``PATH:A-B``), evenly spread, skipping
    scan `exclude` (the parity scan); `source` None: `count` simulated OS0-128 lab scans.
    Returns (frames, description)."""
    if count < 1:
        raise ConfigError(f"calibration frames: expected at least 1, found {count}")
    if source is None:
        tmp = Path(tempfile.mkdtemp(prefix="lidarenh-calibrate-"))
        try:
            path = simulate_sequence("lab-easy", count, out=tmp / "scans", layout="ouster-ros",
                                     seed=1)
            recording = open_recording(path)
            frames = [recording[i] for i in range(len(recording))]
            return frames, f"simulator lab-easy seed 1 scans 0-{count - 1}"
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    path, scans = _scan_range(str(source))
    recording = open_calibration_source(path)
    scans = scans or range(len(recording))
    if not (0 <= scans[0] and scans[-1] < len(recording)):
        raise ConfigError(f"{source}: expected scans within 0-{len(recording) - 1}")
    pool = [i for i in scans if i != exclude] or list(scans)
    picked = sorted({pool[round(k)] for k in np.linspace(0, len(pool) - 1, min(count, len(pool)))})
    return [recording[i] for i in picked], f"{source} scans {','.join(map(str, picked))}"


class ImageFrame:
    """One image of a one-channel folder of lidar images (lidarenh.io.images), read the way
    :func:`lidarenh.export.model_input` reads a LidarFrame: ``channel(name)``, ``valid``, and
    the channel as an attribute (None for the others)."""

    def __init__(self, image: np.ndarray, valid: np.ndarray, channel: str):
        self.image, self.valid, self.name = image, valid, channel

    def channel(self, name: str) -> np.ndarray:
        if name != self.name:
            raise LidarEnhError(f"calibration images: expected channel {name!r}, found "
                                f"{self.name!r}")
        return self.image

    def __getattr__(self, name: str):
        if name in CHANNELS:  # another channel: absent, as on a LidarFrame without it
            return self.image if name == self.name else None
        raise AttributeError(name)


class ImageFrames:
    """A one-channel image folder as a sequence of :class:`ImageFrame` (len, [i])."""

    def __init__(self, folder: ImageFolder):
        if len(folder.channels) != 1:
            raise ConfigError(f"{folder.path}: expected one channel to calibrate on, found "
                              f"{', '.join(folder.channels)}")
        self.folder, self.name = folder, folder.channels[0]

    def __len__(self) -> int:
        return len(self.folder)

    def __getitem__(self, index: int) -> ImageFrame:
        return ImageFrame(*self.folder.image(index, self.name), self.name)


def open_calibration_source(path: str):
    """A recording, or a one-channel image folder (``DIR?channel=C&scale=S``) as frames."""
    images = parse_image_source(path)
    return open_recording(path) if images is None else ImageFrames(ImageFolder(images))


def _scan_range(source: str) -> tuple[str, range | None]:
    """``PATH:A-B`` -> (PATH, range(A, B + 1)); a plain path -> (path, None)."""
    match = re.fullmatch(r"(.+):(\d+)-(\d+)", source)
    if match is None or Path(source).exists():
        return source, None
    first, last = int(match[2]), int(match[3])
    if last < first:
        raise ConfigError(f"{source}: expected a scan range A-B with A <= B")
    return match[1], range(first, last + 1)


def first_readable_source(sources: Sequence | None) -> str | None:
    """The first training source (the checkpoint's data summary) that opens as a recording."""
    for entry in sources or ():
        path = entry.get("path") if isinstance(entry, dict) else entry
        if not isinstance(path, str) or not Path(path.split("?", 1)[0]).exists():
            continue
        try:
            if len(open_recording(path)):
                return path
        except LidarEnhError:
            continue  # an image folder or a store: not a recording of scans
    return None


class InputReader(CalibrationDataReader):
    """Calibration inputs for onnxruntime: yields ``{"input": (1, C, H, W) float32}`` each."""

    def __init__(self, inputs: Sequence[np.ndarray]):
        self._inputs: Iterator[np.ndarray] = iter(inputs)

    def get_next(self) -> dict[str, np.ndarray] | None:
        x = next(self._inputs, None)
        return None if x is None else {"input": np.ascontiguousarray(x, np.float32)}


def quantize_onnx(float_model: Path, out: Path, inputs: Sequence[np.ndarray], *,
                  quant_format: str = "qdq", per_channel: bool = True) -> None:
    """Write the int8 version of the float ONNX graph `float_model` to `out`.

    Args:
        inputs: calibration inputs, each (1, C, H, W) float32 as the graph takes them.
        quant_format: "qdq" or "qoperator" (see the module docstring).
        per_channel: one weight scale per output channel (else one per tensor).
    """
    if quant_format not in QUANT_FORMATS:
        raise ConfigError(f"quantization format: expected one of {', '.join(QUANT_FORMATS)}, "
                          f"found {quant_format!r}")
    reader = InputReader(inputs)
    with tempfile.TemporaryDirectory(prefix="lidarenh-quant-") as tmp:
        prepared = Path(tmp) / "prepared.onnx"
        quant_pre_process(str(float_model), str(prepared), skip_symbolic_shape=True)
        quantize_static(
            str(prepared), str(out), reader,
            quant_format=QuantFormat.QDQ if quant_format == "qdq" else QuantFormat.QOperator,
            per_channel=per_channel, activation_type=QuantType.QUInt8,
            weight_type=QuantType.QInt8,
        )


def int8_parity(reference: np.ndarray, quantized: np.ndarray) -> dict[str, float]:
    """PSNR (dB, peak 1 normalised unit), MAE and largest |difference| of `quantized` against
    `reference` (same shape, normalised units)."""
    diff = np.asarray(quantized, np.float64) - np.asarray(reference, np.float64)
    mse = float(np.mean(diff**2))
    psnr = math.inf if mse == 0 else 10.0 * math.log10(1.0 / mse)
    return {"psnr_db": psnr, "mae": float(np.mean(np.abs(diff))),
            "max_abs_diff": float(np.abs(diff).max())}


def check_int8_parity(parity: dict[str, float], min_psnr_db: float, what: str) -> None:
    """LidarEnhError (nothing written) when the int8 graph's PSNR is under `min_psnr_db`."""
    if not parity["psnr_db"] >= min_psnr_db:
        raise LidarEnhError(
            f"{what}: the int8 model reaches {parity['psnr_db']:.1f} dB PSNR against the float "
            f"model (expected at least {min_psnr_db:.1f} dB); not written"
        )


def calibration_inputs(frames: Sequence[LidarFrame],
                       to_input: Callable[[LidarFrame], np.ndarray]) -> list[np.ndarray]:
    """The network input of each frame (`to_input`: frame -> (1, C, H, W) float32)."""
    return [np.ascontiguousarray(to_input(frame), np.float32) for frame in frames]
