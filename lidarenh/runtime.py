"""Run exported models (``lidarenh export``) with onnxruntime or TorchScript only.

This module imports neither Lightning nor any training code: numpy at the top, onnxruntime or
torch (for TorchScript files) when a model is loaded. Exported SR and colorization models get
the same call signatures as the in-process models of :mod:`lidarenh.sampling.enhance`, so the
sampler treats both alike:

* :class:`ExportedSuperResolver`: ``(image (H, W) sensor units, valid (H, W) bool) ->
  (sH, sW) float32 sensor units``, 0 where the nearest-upsampled validity is False;
* :class:`ExportedColorizer`: ``uint8 (H, W) luminance -> uint8 (H, W, 3) sRGB``, black where
  the luminance is 0; a range-rank colorizer (colour spec ``net_input: range_rank``) also
  takes the sampler's ``source`` (channel name, float image, range), as the in-process one. A
  card of an older colour spec is converted at load, with a one-line warning.

Every folder is checked before use: ``model.json`` must be a lidarenh card and the model file's
sha256 must match the one the card records; a corrupt model file is refused in one sentence.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from lidarenh.devices import ort_providers, resolve_device
from lidarenh.errors import fail
from lidarenh.io.paths import sha256_file
from lidarenh.preprocess.colour_convert import current_record
from lidarenh.preprocess.colour_input import image_input, needs_range, sees_luminance, stored_spec
from lidarenh.preprocess.value_transforms import denormalize_array, normalize_array

CARD_FORMAT = "lidarenh-exported/1"
MODEL_FILES = {"onnx": "model.onnx", "torchscript": "model.pt"}
# onnxruntime graph optimisation levels a card may ask for ("all" adds the NCHWc layout
# transforms: faster for wide layers, slower for the few-channel layers of a sensor-rate model)
ORT_LEVELS = ("basic", "extended", "all")


def read_card(folder: str | Path) -> dict:
    """The validated ``model.json`` of an exported model folder."""
    folder = Path(folder)
    card_path = folder / "model.json"
    if not folder.is_dir():
        raise fail(folder, "an exported model folder (lidarenh export)", "no such folder")
    if not card_path.is_file():
        raise fail(folder, "an exported model folder with model.json", "no model.json")
    try:
        card = json.loads(card_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise fail(card_path, "a model card in JSON", "invalid JSON") from None
    if not isinstance(card, dict) or card.get("format") != CARD_FORMAT:
        raise fail(card_path, f"a {CARD_FORMAT} model card", "another kind of file")
    for key in ("kind", "backend", "file", "sha256"):
        if key not in card:
            raise fail(card_path, f"a model card with {key!r}", "none")
    if card["backend"] not in MODEL_FILES:
        raise fail(card_path, "backend onnx or torchscript", repr(card["backend"]))
    return card


# onnxruntime's own exception types (pybind11 classes, not RuntimeError subclasses)
ORT_ERRORS = ("Fail", "InvalidArgument", "InvalidGraph", "InvalidProtobuf", "NoSuchFile",
              "NoModel", "NotImplemented", "RuntimeException", "EPFail")


def backend_errors(backend: str) -> tuple[type[BaseException], ...]:
    """What onnxruntime or torch.jit raise for a damaged or unsuitable model file.

    torch's c10::Error is a RuntimeError; onnxruntime adds its own types and, when its
    session setup reads a garbled graph, UnicodeDecodeError (a ValueError). A TypeError,
    AttributeError ... of lidarenh's is none of these and keeps its traceback.
    """
    common = (RuntimeError, ValueError, OSError)
    if backend != "onnx":
        return common
    from onnxruntime.capi import onnxruntime_pybind11_state as state

    return common + tuple(getattr(state, name) for name in ORT_ERRORS if hasattr(state, name))


class Backend:
    """One exported graph: ``(B, C, H, W) float32 -> float32`` numpy in, numpy out.

    `threads`: onnxruntime intra-op threads (None: its default, all cores); TorchScript uses
    torch's global setting (``torch.set_num_threads``). `optimization`: onnxruntime graph
    optimisation level, one of :data:`ORT_LEVELS` (the card's ``onnxruntime`` entry).
    """

    def __init__(self, backend: str, path: Path, threads: int | None = None,
                 optimization: str = "all", device: str = "cpu"):
        self.backend, self.path = backend, Path(path)
        self.device = resolve_device(device, "onnx" if backend == "onnx" else "torch")
        try:
            if backend == "onnx":
                import onnxruntime as ort

                options = ort.SessionOptions()
                options.log_severity_level = 3
                if threads:
                    options.intra_op_num_threads = int(threads)
                level = {"basic": "ORT_ENABLE_BASIC", "extended": "ORT_ENABLE_EXTENDED"}
                options.graph_optimization_level = getattr(
                    ort.GraphOptimizationLevel, level.get(optimization, "ORT_ENABLE_ALL"))
                self._session = ort.InferenceSession(
                    str(path), options, providers=ort_providers(self.device)
                )
            else:
                import torch

                self._module = torch.jit.load(str(path), map_location=self.device).eval()
        except ImportError as exc:
            raise fail(path, f"the {exc.name} package to run it", "it is not installed "
                       '(pip install "lidarenh[export]")') from None
        except backend_errors(backend) as exc:
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:120]
            raise fail(path, f"a loadable {backend} model", f"a damaged file ({first})") from None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=np.float32)
        if self.backend == "onnx":
            return self._session.run(None, {"input": x})[0]
        import torch

        with torch.inference_mode():
            return self._module(torch.from_numpy(x).to(self.device)).cpu().numpy()


def fastest_optimization(path: Path, x: np.ndarray, repeat: int = 2) -> tuple[str, dict]:
    """The onnxruntime optimisation level ("extended" or "all") that runs the ONNX graph at
    `path` fastest on `x` with one thread (best of `repeat` after a warm-up, this process's CPU
    clock, so other processes on a shared machine do not decide it), and the CPU ms of each."""
    ms = {}
    for level in ("extended", "all"):
        graph = Backend("onnx", path, threads=1, optimization=level)
        graph(x)
        best = float("inf")
        for _ in range(repeat):
            t = time.process_time()
            graph(x)
            best = min(best, 1e3 * (time.process_time() - t))
        ms[level] = round(best, 2)
    return min(ms, key=ms.get), ms


def run_backend(backend: str, path: Path, x: np.ndarray) -> np.ndarray:
    """Load `path` with `backend` and run it once on `x` (used by the export parity check)."""
    return Backend(backend, path)(x)


class ExportedModel:
    """An exported model folder: its card and its graph, checked against each other."""

    def __init__(self, folder: str | Path, threads: int | None = None, device: str = "cpu"):
        self.folder = Path(folder)
        self.card = read_card(self.folder)
        model_path = self.folder / self.card["file"]
        if not model_path.is_file():
            raise fail(self.folder, f"the model file {self.card['file']} named in model.json",
                       "no such file")
        if sha256_file(model_path) != self.card["sha256"]:
            raise fail(model_path, "the weights model.json describes (sha256 "
                       f"{self.card['sha256'][:12]}...)", "a file with another checksum")
        self.kind: str = self.card["kind"]
        self.multiple = int(self.card.get("pad_multiple") or 1)
        level = (self.card.get("onnxruntime") or {}).get("graph_optimization", "all")
        if level not in ORT_LEVELS:
            raise fail(self.folder / "model.json", "an onnxruntime graph_optimization of "
                       f"{', '.join(ORT_LEVELS)}", repr(level))
        self.graph = Backend(self.card["backend"], model_path, threads, level, device)
        self._check_shapes(model_path)

    def _check_shapes(self, model_path: Path) -> None:
        """Run the graph once on a small input: its output must have the shape the card says
        (a card beside another model's weights, re-hashed, is caught here)."""
        h = max(16, self.multiple)
        scale = int(self.card.get("scale") or 1)
        channels = 3 if self.kind == "colorize" else 1
        expected = (1, channels, h * scale, 2 * h * scale)
        inputs = self.in_channels
        try:
            found = tuple(self.graph(np.zeros((1, inputs, h, 2 * h), np.float32)).shape)
        except backend_errors(self.card["backend"]) as exc:  # the graph refuses a (1,1,H,W)
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:120]
            found = f"a model that fails on it ({first})"
        if found != expected:
            raise fail(model_path, f"a {self.kind} model giving {expected} for a (1, {inputs}, "
                       f"{h}, {2 * h}) input as model.json says", str(found))

    @property
    def in_channels(self) -> int:
        """The input's channels, as the card states (1 in cards that predate the field)."""
        shape = (self.card.get("input") or {}).get("shape") or [1, 1]
        return int(shape[1]) if isinstance(shape[1], int) else 1

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """(B, C, H, W) float32 -> the graph's output, padded to its multiple and cropped."""
        h, w = x.shape[-2:]
        ph, pw = (-h) % self.multiple, (-w) % self.multiple
        if pw:  # azimuth wraps around, as many times as an image narrower than it needs
            x = np.take(x, np.arange(w + pw) % w, axis=-1)
        if ph:
            x = np.concatenate([x, np.repeat(x[..., -1:, :], ph, axis=-2)], axis=-2)
        y = self.graph(x)
        s = y.shape[-1] // x.shape[-1]
        return y[..., : h * s, : w * s]


def _normalize(x: np.ndarray, norm: dict) -> np.ndarray:
    """numpy twin of lidarenh.preprocess.normalize.normalize (no mask) for a card's
    normalization; the reference that runtime_kernels' normalized_input is tested against."""
    return normalize_array(x, norm.get("transform", "linear"), float(norm.get("scale", 1.0)))


def _denormalize(y: np.ndarray, norm: dict) -> np.ndarray:
    """numpy twin of lidarenh.preprocess.normalize.denormalize (no mask) for a card's
    normalization; the reference that runtime_kernels' masked_output is tested against."""
    return denormalize_array(y, norm.get("transform", "linear"), float(norm.get("scale", 1.0)))


class ExportedSuperResolver:
    """An exported SR model with the call signature of enhance.SuperResolver."""

    def __init__(self, folder: str | Path, threads: int | None = None, device: str = "cpu"):
        self.model = ExportedModel(folder, threads, device)
        if self.model.kind != "sr":
            raise fail(folder, "an exported 'sr' model", f"a {self.model.kind!r} model")
        self.info = self.model.card
        self.channel = self.info.get("channel") or "range"
        self.scale = int(self.info.get("scale") or 2)
        self.norm = self.info.get("normalization") or {}
        self.path = str(folder)
        from lidarenh import runtime_kernels  # deferred to a model's loading: numba

        self._normalized, self._masked = runtime_kernels.kernels(
            self.norm.get("transform", "linear"))
        self._factor = runtime_kernels.factor(self.norm)

    def __call__(self, image: np.ndarray, valid: np.ndarray) -> np.ndarray:
        valid = np.ascontiguousarray(valid, bool)
        x = self._normalized(np.ascontiguousarray(image, np.float32), valid,
                             self._factor)  # _normalize(x) * valid
        y = self.model(x[None, None])[0, 0]  # (sH, sW)
        if y.dtype != np.float32 or not (y.flags.writeable and y.flags.c_contiguous):
            y = np.array(y, np.float32)  # the kernel writes in place: this call's own array
        # max(_denormalize(y), 0) * the nearest-upsampled validity, in place
        return self._masked(y, valid, self.scale, self._factor)


class ExportedColorizer:
    """An exported colorization model with the call signature of enhance.ColorizerModel."""

    def __init__(self, folder: str | Path, threads: int | None = None, device: str = "cpu"):
        self.model = ExportedModel(folder, threads, device)
        if self.model.kind != "colorize":
            raise fail(folder, "an exported 'colorize' model", f"a {self.model.kind!r} model")
        card = self.model.folder / "model.json"
        self.info = self.model.card
        if self.info.get("colour_spec"):  # an older spec: converted, with a one-line warning
            self.info = current_record(self.info, str(card), "colour_spec")
        self.path = str(folder)
        self.spec = stored_spec(self.info.get("colour_spec"), str(card))
        channels = 1 + (not sees_luminance(self.spec))
        if self.model.in_channels != channels:
            raise fail(card, f"a graph of {channels} input channels for its colour_spec",
                       f"{self.model.in_channels}")

    @property
    def needs_range(self) -> bool:
        return needs_range(self.spec)

    def __call__(self, image: np.ndarray, source: tuple | None = None) -> np.ndarray:
        """`source`: (channel name, float image, range) for a "range_rank" colorizer."""
        lum = np.asarray(image, np.float32)[None, None] / 255.0  # (1, 1, H, W)
        if not sees_luminance(self.spec):
            seen = image_input(self.spec, lum[0, 0], source, self.path)[None, None]
            lum = np.concatenate([lum, seen.astype(np.float32)], axis=1)  # (1, 2, H, W)
        rgb = self.model(lum)[0]  # (3, H, W) in [0, 1]
        out = np.rint(np.transpose(rgb, (1, 2, 0)) * 255.0).clip(0, 255).astype(np.uint8)
        out[np.asarray(image) == 0] = 0
        return out


def load_exported(
    folder: str | Path, threads: int | None = None
) -> ExportedSuperResolver | ExportedColorizer:
    """The runtime model of an exported folder, by the kind its card states (`threads`: see
    :class:`Backend`)."""
    kind = read_card(folder)["kind"]
    if kind == "sr":
        return ExportedSuperResolver(folder, threads)
    if kind == "colorize":
        return ExportedColorizer(folder, threads)
    raise fail(folder, "an exported 'sr' or 'colorize' model", f"a {kind!r} model")
