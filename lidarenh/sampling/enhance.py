"""A frame's images for keypoints: rng, sig, and their super-resolved / colorized versions.

Follows the paper's Algorithm 1 with models trained here:

* ``rng`` = gamma(range), ``sig`` = CLAHE-below-p_thresh + gamma(signal)
  (lidarenh.preprocess.paper; 8-bit outputs);
* ``rng_2r`` / ``sig_2r``: the SR network runs on the channel in the units it was trained in
  (the checkpoint's normalization), its 2x output is then preprocessed like the native image.
  The paper super-resolved the preprocessed 8-bit image with a camera-trained model; our models
  are trained on normalised sensor units, so SR comes first and the 8-bit mapping second;
* ``sig_c`` / ``sig_2r_c``: the colorizer predicts chroma for the preprocessed signal image as
  luminance (L = pixel / 255), composed to sRGB with kornia (uint8 (H, W, 3)).

Pixels without a return stay 0 in every image (SR outputs are masked by the nearest-upsampled
validity), so no keypoint is placed on empty sky by the enhancement.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lidarenh.devices import resolve_device
from lidarenh.errors import fail
from lidarenh.io.frame import LidarFrame
from lidarenh.preprocess.colour_input import image_input, needs_range
from lidarenh.preprocess.paper import preprocess_range, preprocess_signal
from lidarenh.sampling.combos import IMAGE_KINDS


class SuperResolver:
    """An SR network from a checkpoint: (H, W) sensor units -> (sH, sW) sensor units."""

    def __init__(self, net, info: dict, path: str = "", device: str = "cpu"):
        self.net, self.info, self.path, self.device = net.to(device), info, path, device
        self.channel = info.get("channel", "range")
        self.scale = int(info.get("scale", 2))
        norm = info.get("normalization") or {}
        # deferred (torch): ONNX-only sampling never builds a SuperResolver
        from lidarenh.preprocess.normalize import DEFAULT_NORMS

        default = DEFAULT_NORMS.get(self.channel, ("linear", 1.0))
        self.transform = norm.get("transform", default[0])
        self.norm_scale = float(norm.get("scale", default[1]))

    def __call__(self, image: np.ndarray, valid: np.ndarray) -> np.ndarray:
        import torch  # deferred: the native-only sampler runs without torch

        from lidarenh.preprocess.normalize import denormalize, normalize

        x = torch.from_numpy(np.asarray(image, np.float32))[None, None]  # (1, 1, H, W)
        m = torch.from_numpy(np.asarray(valid, bool))[None, None]
        with torch.inference_mode():
            x = normalize(x, self.transform, self.norm_scale, m).to(self.device)
            y = self.net(x).cpu()  # (1, 1, sH, sW)
            y = denormalize(y, self.transform, self.norm_scale).clamp_min(0)
        keep = np.repeat(np.repeat(np.asarray(valid, bool), self.scale, 0), self.scale, 1)
        return (y[0, 0].numpy() * keep).astype(np.float32)


class ColorizerModel:
    """A colorization network from a checkpoint: uint8 (H, W) luminance -> uint8 (H, W, 3) sRGB.

    A checkpoint whose colour spec has the "range_rank" network input also needs
    the float channel the image was made from, its name and the range at the image's size
    (:func:`lidarenh.preprocess.colour_input.network_input`).
    """

    def __init__(self, net, info: dict, path: str = "", spec=None, device: str = "cpu"):
        self.net, self.info, self.path, self.spec = net.to(device), info, path, spec
        self.device = device

    @property
    def needs_range(self) -> bool:
        return needs_range(self.spec)

    def __call__(self, image: np.ndarray, source: tuple | None = None) -> np.ndarray:
        """`source`: (channel name, float image, range) for a "range_rank" checkpoint."""
        import torch  # deferred, as kornia is: only colorization needs them

        from lidarenh.preprocess.colour import compose_rgb

        lum = np.asarray(image, np.float32) / 255.0  # (H, W)
        seen = torch.from_numpy(image_input(self.spec, lum, source, self.path))[None, None]
        lum = torch.from_numpy(lum)[None, None]  # (1, 1, H, W)
        with torch.inference_mode():
            rgb = compose_rgb(lum, self.net(seen.to(self.device)).cpu())[0]  # (3, H, W) in [0, 1]
        out = np.rint(rgb.permute(1, 2, 0).numpy() * 255.0).astype(np.uint8)
        out[np.asarray(image) == 0] = 0
        return out


def load_super_resolver(path: str | Path, device: str = "cpu") -> SuperResolver:
    """An SR checkpoint (kind "sr") -> SuperResolver on `device` (lidarenh.devices); wrong
    kind -> LidarEnhError."""
    from lidarenh.checkpoint import load_checkpoint  # deferred: torch

    net, info, _ = load_checkpoint(path, expected_kind="sr")
    if int(info.get("scale", 2)) != 2:
        raise fail(path, "a x2 super-resolution checkpoint", f"x{info.get('scale')}")
    return SuperResolver(net, info, str(path), resolve_device(device))


def load_colorizer(path: str | Path, device: str = "cpu") -> ColorizerModel:
    """A colorization checkpoint (kind "colorize") -> ColorizerModel on `device`; wrong kind
    -> error."""
    from lidarenh.checkpoint import checkpoint_spec, load_checkpoint  # deferred: torch

    net, info, _ = load_checkpoint(path, expected_kind="colorize")
    return ColorizerModel(net, info, str(path), checkpoint_spec(info, str(path)),
                          resolve_device(device))


@dataclass
class Enhancer:
    """Makes the image kinds of a frame.

    Attributes:
        super_resolvers: channel ("range" / "signal") -> SR model for that channel.
        colorizer: colorization model, or None.
        signal_channel: the frame channel used as ``sig`` (the paper's signal image).
        preprocess: keyword options of the paper's preprocessing (gamma, p_thresh, ...).
    """

    super_resolvers: dict[str, SuperResolver] = field(default_factory=dict)
    colorizer: ColorizerModel | None = None
    signal_channel: str = "signal"
    preprocess: dict = field(default_factory=dict)
    # image -> seconds the latest call spent making it (a base image: SR + preprocessing; a
    # colour image: the colorizer on its base); see cost()
    seconds: dict[str, float] = field(default_factory=dict, repr=False, compare=False)
    # the same in this process's CPU seconds (time.process_time): on a shared machine, what
    # the work costs without the waits for other processes (eval/bench_pipeline.py)
    cpu_seconds: dict[str, float] = field(default_factory=dict, repr=False, compare=False)

    def available(self, frame: LidarFrame) -> set[str]:
        """Image kinds this enhancer can make for `frame`."""
        have = {"range"} | (
            {"signal"} if getattr(frame, self.signal_channel) is not None else set()
        )
        out = set()
        for kind, (channel, sr, colour) in IMAGE_KINDS.items():
            if (
                channel in have
                and (not sr or channel in self.super_resolvers)
                and (not colour or self.colorizer is not None)
            ):
                out.add(kind)
        return out

    def _prep(self, channel: str, image: np.ndarray, valid: np.ndarray | None) -> np.ndarray:
        """The paper's preprocessing; `valid` (pixels with a return) stay the only lit ones
        (range lights its pixels > 0 and takes no mask)."""
        opts = dict(self.preprocess)
        if channel == "range":
            for key in ("p_thresh", "clip_limit", "tile_px"):
                opts.pop(key, None)
            return preprocess_range(image, **opts)
        return preprocess_signal(image, valid, **opts)

    def __call__(self, frame: LidarFrame, kinds: list[str] | set[str]) -> dict[str, np.ndarray]:
        """image kind -> image (uint8 (H, W) or (H, W, 3)) for each requested kind it can make."""
        can = self.available(frame)
        wanted = [k for k in kinds if k in can]
        raw = {"range": frame.range, "signal": getattr(frame, self.signal_channel)}
        out: dict[str, np.ndarray] = {}
        floats: dict[str, np.ndarray] = {}  # base image -> the float image it was made from
        self.seconds, self.cpu_seconds = {}, {}
        for kind in sorted(wanted, key=lambda k: IMAGE_KINDS[k][1:]):  # base images first
            channel, sr, colour = IMAGE_KINDS[kind]
            base = _base(kind)
            if base not in out:
                t0, c0 = time.perf_counter(), time.process_time()
                image, valid = raw[channel], frame.valid
                if sr:
                    model = self.super_resolvers[channel]
                    image = model(image, valid)
                    # the range preprocessing takes its pixels from the image (> 0): no mask
                    valid = None if channel == "range" else np.repeat(
                        np.repeat(valid, model.scale, 0), model.scale, 1)
                out[base] = self._prep(channel, image, valid)
                floats[base] = image
                self.seconds[base] = time.perf_counter() - t0
                self.cpu_seconds[base] = time.process_time() - c0
            if colour:
                t0, c0 = time.perf_counter(), time.process_time()
                source = self._colour_source(frame, floats[base])
                out[kind] = (self.colorizer(out[base]) if source is None
                             else self.colorizer(out[base], source))
                self.seconds[kind] = time.perf_counter() - t0
                self.cpu_seconds[kind] = time.process_time() - c0
        return {k: out[k] for k in wanted}

    def _colour_source(self, frame: LidarFrame, image: np.ndarray) -> tuple | None:
        """(channel, float image, range at its size) for a colorizer that needs range; the
        range of an SR image is the native one repeated (its ranks only weigh the signal)."""
        if self.colorizer is None or not getattr(self.colorizer, "needs_range", False):
            return None
        k = image.shape[0] // frame.range.shape[0]
        rng = np.repeat(np.repeat(frame.range, k, 0), k, 1) if k > 1 else frame.range
        return self.signal_channel, image, rng

    def cost(self, kinds) -> float:
        """Seconds the latest call spent on `kinds` and the base images they are made from
        (a method that uses rng only is not charged for the SR and colour images of others)."""
        need = {k for kind in kinds for k in (kind, _base(kind))}
        return sum(self.seconds.get(k, 0.0) for k in need)


def _base(kind: str) -> str:
    """The grey image a kind is made from (itself for grey kinds): sig_2r_c -> sig_2r."""
    channel, sr, _ = IMAGE_KINDS[kind]
    return f"{'rng' if channel == 'range' else 'sig'}{'_2r' if sr else ''}"
