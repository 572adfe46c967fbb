"""Export a trained checkpoint for the sampler: ONNX or TorchScript plus a ``model.json`` card.

What is exported is the network in the units it was trained in, with training-only parts folded
away (spectral norm is folded into plain weights; batch norm runs in eval mode):

* ``sr``: ``input`` (B, 1, H, W) float32 normalised units -> ``output`` (B, 1, sH, sW) float32
  normalised units. The card carries the channel, scale and normalisation constants, so the
  runtime (:mod:`lidarenh.runtime`) maps sensor units in and out with numpy alone.
* ``colorize``: ``input`` (B, 1, H, W) float32 luminance in [0, 1] (the paper's preprocessed
  signal / 255) -> ``output`` (B, 3, H, W) float32 sRGB in [0, 1]. The Lab -> sRGB composition
  is inside the graph, so the runtime needs no kornia. A colorizer whose network sees more
  than L (colour spec ``net_input`` "range_rank" or "luminance_rank") takes (B, 2, H, W): L,
  then that input (:func:`lidarenh.preprocess.colour_input.image_input`, which the runtime
  computes with numpy from the card's ``colour_spec``).

Height and width are dynamic. The colorizer's encoder halves the image several times, so its
card states ``pad_multiple``; the runtime pads (circularly in azimuth, replicating rows) to it
and crops back, exactly as the eager network does internally.

Before anything is written, the exported model is run on a real scan (or, when none is given,
a simulated one) and compared with the eager network: if the largest absolute difference
exceeds ``PARITY_TOLERANCE`` (normalised units) nothing is written and LidarEnhError is raised.
The output folder appears atomically (:class:`lidarenh.io.atomic.AtomicOutput`): it is built
beside its final name and renamed onto it when complete; an older export stays until then.
"""

from __future__ import annotations

import json
import platform
import shutil
import tempfile
import warnings
from dataclasses import dataclass
from datetime import datetime, timezone
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import nn

import lidarenh
from lidarenh.checkpoint import load_checkpoint, read_checkpoint
from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.io.atomic import AtomicOutput
from lidarenh.io.frame import LidarFrame
from lidarenh.io.sources import open_recording
from lidarenh.nets.colorizer import remove_spectral_norm
from lidarenh.preprocess.colour_input import image_input, sees_luminance, stored_spec
from lidarenh.preprocess.normalize import normalize
from lidarenh.runtime import (
    CARD_FORMAT,
    MODEL_FILES,
    fastest_optimization,
    run_backend,
    sha256_file,
)
from lidarenh.sim import simulate_sequence

if TYPE_CHECKING:
    from lidarenh.quantize import Int8Settings

FORMATS = ("onnx", "torchscript")
PARITY_TOLERANCE = 1e-4
ONNX_OPSET = 17


class ColorizeToRGB(nn.Module):
    """Colorizer + Lab -> sRGB composition: luminance (B, 1, H, W) -> sRGB (B, 3, H, W); with
    `seen`, (B, 2, H, W) luminance and the network's own input (a spec ``net_input`` other
    than "luminance")."""

    def __init__(self, net: nn.Module, seen: bool = False):
        super().__init__()
        self.net, self.seen = net, seen

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        from lidarenh.preprocess.colour import compose_rgb  # deferred: kornia, colour only

        luminance = x[:, :1] if self.seen else x
        return compose_rgb(luminance, self.net(x[:, 1:] if self.seen else x))


@dataclass
class ExportResult:
    """What :func:`export_checkpoint` wrote and measured."""

    out: Path
    card: dict

    @property
    def max_abs_diff(self) -> float:
        return float(self.card["parity"]["max_abs_diff"])


def exportable(net: nn.Module, kind: str, info: dict | None = None) -> tuple[nn.Module, int]:
    """The module to export for a checkpoint of `kind` (`info`: its lidarenh record, whose
    colour spec says what a colorizer sees) and the side multiple it needs.

    Spectral-norm parametrizations are folded into plain weights (identical eval outputs).
    """
    net = net.eval()
    if kind == "sr":
        return net, 1
    if kind == "colorize":
        remove_spectral_norm(net)
        seen = not sees_luminance(stored_spec((info or {}).get("spec")))
        return ColorizeToRGB(net, seen).eval(), int(getattr(net, "multiple", 1))
    raise ConfigError(f"cannot export a {kind!r} model: expected an 'sr' or 'colorize' checkpoint")


def model_input(frame: LidarFrame, kind: str, info: dict, multiple: int = 1) -> torch.Tensor:
    """The network input a scan gives, as the sampler would make it.

    Returns:
        (1, 1, H', W') float32: normalised channel (sr) or luminance in [0, 1] (colorize; (1,
        2, H', W') with the network's input after it unless it sees L), padded to
        `multiple` (circular in azimuth, replicated rows) when needed.
    """
    if kind == "sr":
        norm = info.get("normalization") or {}
        channel = info.get("channel", "range")
        image = torch.from_numpy(frame.channel(channel))[None, None]
        mask = torch.from_numpy(frame.valid)[None, None]
        x = normalize(image, norm.get("transform", "linear"), float(norm.get("scale", 1.0)), mask)
    else:
        # deferred: kornia and OpenCV, needed by colorization exports only
        from lidarenh.preprocess.paper import preprocess_signal

        spec = resolve_spec_dict(info.get("spec"))  # none given: the "lab" preset's L
        name = spec.luminance
        if getattr(frame, name) is None and spec.fallback_luminance is not None:
            name = spec.fallback_luminance
        lum = frame.channel(name)
        prep = preprocess_signal(lum, frame.valid, p_thresh=spec.p_thresh, gamma=spec.gamma)
        x = torch.from_numpy(prep.astype(np.float32) / 255.0)[None, None]
        if not sees_luminance(spec):
            seen = image_input(spec, x[0, 0].numpy(), (name, lum, frame.range), str(frame.source))
            x = torch.cat([x, torch.from_numpy(seen)[None, None]], dim=1)
    return pad_to_multiple(x, multiple)


def _numpy_input(frame: LidarFrame, kind: str, info: dict, multiple: int) -> np.ndarray:
    """:func:`model_input` as numpy (1, C, H', W') float32 (int8 calibration inputs)."""
    return model_input(frame, kind, info, multiple).numpy()


def resolve_spec_dict(spec: dict | None):
    """ColourSpec from the plain version-5 dict a loaded colorize checkpoint holds (None: the
    "lab" preset)."""
    from lidarenh.preprocess.colour import SPECS, ColourSpec  # deferred: kornia, colour only

    return ColourSpec(**spec) if spec else SPECS["lab"]


def pad_to_multiple(x: torch.Tensor, multiple: int) -> torch.Tensor:
    """Pad (B, C, H, W) to sides divisible by `multiple`: circular in W, replicate in H."""
    h, w = x.shape[-2:]
    ph, pw = (-h) % multiple, (-w) % multiple
    if pw:
        x = torch.nn.functional.pad(x, (0, pw, 0, 0), mode="circular")
    if ph:
        x = torch.nn.functional.pad(x, (0, 0, 0, ph), mode="replicate")
    return x


def _write_model(module: nn.Module, example: torch.Tensor, fmt: str, path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tracer warnings about shape-dependent Python branches
        if fmt == "onnx":
            torch.onnx.export(
                module, (example,), str(path), input_names=["input"], output_names=["output"],
                dynamic_axes={"input": {0: "batch", 2: "height", 3: "width"},
                              "output": {0: "batch", 2: "out_height", 3: "out_width"}},
                opset_version=ONNX_OPSET, dynamo=False,
            )
        else:
            with torch.no_grad():
                traced = torch.jit.trace(module, (example,), check_trace=False)
            traced = torch.jit.freeze(traced.eval())
            torch.jit.save(traced, str(path))


def _checkpoint_metrics(ckpt: dict) -> dict:
    """Validation metrics a Lightning checkpoint remembers (ModelCheckpoint scores)."""
    out: dict = {}
    for key, state in (ckpt.get("callbacks") or {}).items():
        if not isinstance(state, dict) or not str(key).startswith("ModelCheckpoint"):
            continue
        monitor = state.get("monitor")
        score = state.get("best_model_score")
        if monitor and score is not None:
            out[f"best/{monitor}"] = float(score)
        current = state.get("current_score")
        if monitor and current is not None:
            out[f"last/{monitor}"] = float(current)
    for key, value in (ckpt.get("lidarenh", {}).get("metrics") or {}).items():
        out[key] = float(value)
    return out


def _downstream(metrics: dict, ckpt: dict | None = None) -> dict | None:
    """The downstream score: every figure DownstreamScore saved in the checkpoint (with the
    epoch it was scored on), else the DownstreamScore keys among the metrics."""
    for key, state in ((ckpt or {}).get("callbacks") or {}).items():
        if str(key).startswith("DownstreamScore") and isinstance(state, dict) and state.get("last"):
            figures = {k: float(v) for k, v in state["last"].items()}
            return {**figures, "epoch": state.get("epoch")}
    found = {k.split("downstream/", 1)[1]: v for k, v in metrics.items() if "downstream/" in k
             and k.startswith("best/")}
    return found or None


def _parity_frame(check_on: str | Path | None, scan: int) -> tuple[LidarFrame, str]:
    """The scan the parity check runs on: `check_on`'s scan `scan`, or a simulated scan."""
    if check_on is not None:
        recording = open_recording(check_on)
        if not 0 <= scan < len(recording):
            raise ConfigError(
                f"{check_on}: scan {scan} does not exist (it has {len(recording)} scans)"
            )
        return recording[scan], f"{check_on}#{scan}"

    tmp = Path(tempfile.mkdtemp(prefix="lidarenh-parity-"))
    try:
        path = simulate_sequence("lab-easy", 1, out=tmp / "scan", layout="ouster-ros", seed=0)
        return open_recording(path)[0], "simulator lab-easy seed 0 scan 0"
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def export_checkpoint(
    checkpoint: str | Path,
    fmt: str,
    out: str | Path,
    *,
    check_on: str | Path | None = None,
    scan: int = 0,
    overwrite: bool = False,
    tolerance: float = PARITY_TOLERANCE,
    int8: Int8Settings | None = None,
) -> ExportResult:
    """Export `checkpoint` as `fmt` ("onnx" or "torchscript") into the folder `out`.

    Args:
        checkpoint: an SR or colorization checkpoint written by a lidarenh training run.
        fmt: "onnx" or "torchscript".
        out: output folder (created; must not exist unless `overwrite`).
        check_on: recording whose scan `scan` is used for the parity check; None = a
            simulated OS0-128 scan.
        tolerance: largest allowed |eager - exported| in normalised units.
        int8: quantize the ONNX graph to int8 (:mod:`lidarenh.quantize`); the card's parity is
            then PSNR / MAE against the float model, ``quantization`` says how it was made.

    Returns:
        :class:`ExportResult` with the folder and the card written into ``model.json``.

    Raises:
        LidarEnhError: bad checkpoint, unknown format, existing `out`, or failed parity.
    """
    if fmt not in FORMATS:
        raise ConfigError(f"unknown export format {fmt!r}: expected one of {', '.join(FORMATS)}")
    if int8 is not None and fmt != "onnx":
        raise ConfigError(f"int8 quantization needs --format onnx, found {fmt!r}")
    out = Path(out)
    output = AtomicOutput(out, overwrite, "output folder")  # refuses an existing `out` now
    net, info, kind = load_checkpoint(checkpoint)
    ckpt = read_checkpoint(checkpoint)
    module, multiple = exportable(net, kind, info)
    frame, parity_source = _parity_frame(check_on, scan)
    x = model_input(frame, kind, info, multiple)  # (1, C, H, W)
    with torch.no_grad():
        eager = module(x).numpy()

    with output as staging:
        staging.mkdir()
        model_path = staging / MODEL_FILES[fmt]
        # Trace on a small crop (fast); the graph keeps height and width dynamic.
        hh = min(x.shape[-2], max(multiple, 32 // multiple * multiple))
        ww = min(x.shape[-1], max(multiple, 128 // multiple * multiple))
        _write_model(module, x[..., :hh, :ww].contiguous(), fmt, model_path)
        diff = _parity(checkpoint, fmt, model_path, x, eager, parity_source, tolerance)
        parity = {"max_abs_diff": diff, "tolerance": tolerance}
        quantization = None
        if int8 is not None:  # the float graph passed; its int8 version replaces it
            # deferred: onnxruntime's quantization tools, int8 exports only
            from lidarenh.quantize import quantize_export

            parity, quantization = quantize_export(
                model_path, int8, partial(_numpy_input, kind=kind, info=info, multiple=multiple),
                x.numpy(), eager, what=str(checkpoint), check_on=check_on, scan=scan,
                train_sources=(info.get("data") or {}).get("sources"))
            parity["float_graph"] = {"max_abs_diff": diff, "tolerance": tolerance}
        card = _card(checkpoint, ckpt, info, kind, fmt, model_path, multiple, x, eager)
        card["parity"] = {**parity, "input": parity_source, "input_shape": list(x.shape)}
        if quantization is not None:
            card["quantization"] = quantization
        if fmt == "onnx":  # the runtime opens the graph at the level measured fastest here
            level, cpu_ms = fastest_optimization(model_path, x.numpy())
            card["onnxruntime"] = {"graph_optimization": level, "cpu_ms_one_thread": cpu_ms}
        (staging / "model.json").write_text(json.dumps(card, indent=2) + "\n")
    return ExportResult(out=out, card=card)


def _parity(checkpoint, fmt: str, model_path: Path, x: torch.Tensor, eager: np.ndarray,
            parity_source: str, tolerance: float) -> float:
    """Largest |exported - eager| on `x`; LidarEnhError (nothing written) when over `tolerance`."""
    exported = run_backend(fmt, model_path, x.numpy())
    if exported.shape != eager.shape:
        raise LidarEnhError(
            f"{checkpoint}: the exported model gives shape {exported.shape} on "
            f"{parity_source}, the checkpoint {eager.shape}; not written"
        )
    diff = float(np.abs(exported - eager).max())
    if not diff <= tolerance:
        raise LidarEnhError(
            f"{checkpoint}: exported {fmt} model differs from the checkpoint by {diff:.2e} "
            f"(tolerance {tolerance:.0e}) on {parity_source}; not written"
        )
    return diff


def _card(checkpoint, ckpt, info, kind, fmt, model_path, multiple, x, y) -> dict:
    """The ``model.json`` contents (see the module docstring)."""
    import onnxruntime  # noqa: F401  (version below; the export extra provides it)

    scale = int(info.get("scale", 1)) if kind == "sr" else 1
    if kind == "sr":
        io = {
            "input": {"name": "input", "shape": [1, 1, "H", "W"], "dtype": "float32",
                      "units": f"normalised {info.get('channel', 'range')}"},
            "output": {"name": "output", "shape": [1, 1, f"{scale}H", f"{scale}W"],
                       "dtype": "float32", "units": f"normalised {info.get('channel', 'range')}"},
        }
    elif not sees_luminance(stored_spec(info.get("spec"))):
        io = {
            "input": {"name": "input", "shape": [1, 2, "H", "W"], "dtype": "float32",
                      "units": "luminance in [0, 1] (preprocessed signal / 255), then the "
                               "network's input (colour_spec net_input, in [0, 1])"},
            "output": {"name": "output", "shape": [1, 3, "H", "W"], "dtype": "float32",
                       "units": "sRGB in [0, 1]"},
        }
    else:
        io = {
            "input": {"name": "input", "shape": [1, 1, "H", "W"], "dtype": "float32",
                      "units": "luminance in [0, 1] (preprocessed signal / 255)"},
            "output": {"name": "output", "shape": [1, 3, "H", "W"], "dtype": "float32",
                       "units": "sRGB in [0, 1]"},
        }
    metrics = _checkpoint_metrics(ckpt)
    versions = {"lidarenh": lidarenh.__version__, "torch": torch.__version__,
                "python": platform.python_version()}
    for name in ("onnx", "onnxruntime"):
        try:
            versions[name] = __import__(name).__version__
        except ImportError:
            pass
    return {
        "format": CARD_FORMAT,
        "kind": kind,
        "backend": fmt,
        "file": model_path.name,
        "sha256": sha256_file(model_path),
        "channel": info.get("channel"),
        "scale": scale,
        "normalization": info.get("normalization"),
        "colour_spec": info.get("spec"),
        "pad_multiple": multiple,
        **io,
        "net": info.get("net"),
        # the training data's units and range (lidarenh.data.value_stats), for the unit check
        "value_statistics": info.get("value_statistics"),
        "training": {"data": info.get("data"), "degradation": info.get("degradation"),
                     "phases": info.get("phases"), "epoch": ckpt.get("epoch"),
                     "global_step": ckpt.get("global_step")},
        "metrics": metrics,
        "downstream": info.get("downstream") or _downstream(metrics, ckpt),
        "versions": versions,
        "source_checkpoint": str(Path(checkpoint).resolve()),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
