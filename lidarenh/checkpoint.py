"""Checkpoints for inference: what a trained model needs besides its weights, and loading it.

Every lidarenh LightningModule adds a ``"lidarenh"`` entry to the Lightning checkpoint it saves
(see :func:`inference_spec`): a plain-data dict that says what kind of model it is and how to
use it without the training code::

    {
        "kind": "sr",                        # "sr", "colorize", ...
        "format": 1,
        "net": {"class_path": "lidarenh.nets.carn.CARN", "init_args": {...}},
        "state_prefix": "net.",              # where the network's weights sit in state_dict
        "channel": "range", "scale": 2, "scales": [2],
        "normalization": {"channel": "range", "transform": "linear", "scale": 100.0},
        ...                                  # kind-specific facts (degradation, data summary)
    }

:func:`load_checkpoint` rebuilds the network from that dict and loads its weights (the one
file without that dict it accepts is the published CARN-M DIV2K state dict,
``carn_m-div2k.pth``, renamed into :class:`lidarenh.nets.carn.CARNM` inside the 8-bit-domain
signal x2 SR model :class:`lidarenh.nets.paper_domain.CameraCARNM`);
:func:`checkpoint_spec` reads a colorization checkpoint's colour spec;
:func:`load_weights` is the weights-only load used for fine-tuning (``init_from``). Every
problem with the file (missing, unreadable, not a lidarenh checkpoint, wrong kind, scale not
trained, shapes that disagree) is a :class:`~lidarenh.errors.LidarEnhError` with one sentence.
"""

from __future__ import annotations

import importlib
import pickle
import struct
import zipfile
from pathlib import Path
from typing import Any

import torch
from torch import nn

from lidarenh.errors import fail
from lidarenh.nets.spec import net_spec
from lidarenh.preprocess.colour_convert import current_record

FORMAT = 1
# Only networks defined in this package are rebuilt from a checkpoint's class path, so a
# checkpoint cannot make us import arbitrary code.
TRUSTED_PACKAGE = "lidarenh."


def inference_spec(kind: str, net: nn.Module, state_prefix: str, **facts: Any) -> dict:
    """The ``"lidarenh"`` dict a module stores in its checkpoint (see the module docstring).

    A network without a ``config`` dict still trains and checkpoints (``"net": None``), but
    :func:`load_checkpoint` cannot rebuild it and says so.
    """
    spec = net_spec(net) if isinstance(getattr(net, "config", None), dict) else None
    return {"kind": kind, "format": FORMAT, "net": spec, "state_prefix": state_prefix, **facts}


# What torch.load raises for a damaged file: its zip reader (RuntimeError, OSError "Invalid
# argument" on a cut-off archive, BadZipFile) and the weights-only unpickler on garbage
# (UnpicklingError, and KeyError/IndexError/struct.error/UnicodeDecodeError from bad opcodes).
UNREADABLE_CHECKPOINT = (pickle.UnpicklingError, zipfile.BadZipFile, EOFError, RuntimeError,
                         ValueError, OSError, KeyError, IndexError, struct.error)


def read_checkpoint(path: str | Path) -> dict:
    """torch.load a checkpoint file onto the CPU (tensors and plain data only).

    Raises LidarEnhError when the file is missing, a folder, or not a readable torch file.
    """
    path = Path(path)
    if not path.exists():
        raise fail(path, "a checkpoint file", "no such file")
    if not path.is_file():
        raise fail(path, "a checkpoint file", "a directory")
    image = _image_format(path)
    if image:
        raise fail(path, "a PyTorch checkpoint", f"a {image} image")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except UNREADABLE_CHECKPOINT as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if "Weights only load failed" in reason:
            reason = "a pickle with objects other than tensors and plain data"
        raise fail(path, "a PyTorch checkpoint", f"an unreadable file ({reason[:120]})") from None
    if not isinstance(ckpt, dict):
        raise fail(path, "a checkpoint dict", f"a {type(ckpt).__name__}")
    return ckpt


# leading bytes of the image files a user may pass by mistake (a photo is not a model)
IMAGE_MAGIC = {b"\x89PNG": "PNG", b"\xff\xd8\xff": "JPEG", b"II*\x00": "TIFF", b"MM\x00*": "TIFF"}


def _image_format(path: Path) -> str | None:
    """"PNG", "JPEG" or "TIFF" when the file starts like one, else None."""
    with open(path, "rb") as fh:
        head = fh.read(4)
    return next((name for magic, name in IMAGE_MAGIC.items() if head.startswith(magic)), None)


def load_checkpoint(
    path: str | Path, expected_kind: str | None = None, *, scale: int | None = None
) -> tuple[nn.Module, dict, str]:
    """Rebuild the network of a lidarenh checkpoint for inference.

    Args:
        path: a ``.ckpt`` written by a lidarenh training run.
        expected_kind: e.g. ``"sr"``; a checkpoint of another kind is an error.
        scale: when given, the checkpoint must have been trained for this upsampling factor.

    Returns:
        ``(net, info, kind)``: the network in eval mode on the CPU, the checkpoint's
        ``"lidarenh"`` dict (channel, scale, normalization, ...), and its kind.
    """
    ckpt = _as_lidarenh(read_checkpoint(path), path)
    info = ckpt["lidarenh"]
    kind = info["kind"]
    if kind == "colorize":  # an older colour spec: converted here, with a one-line warning
        info = current_record(info, str(path))
    if expected_kind is not None and kind != expected_kind:
        raise fail(path, f"a {expected_kind!r} checkpoint", f"a {kind!r} checkpoint")
    if scale is not None and "scales" in info and scale not in info["scales"]:
        trained = ", ".join(f"x{s}" for s in info["scales"])
        raise fail(path, f"a model trained for x{scale}", f"one trained for {trained}")
    net = build_net(info.get("net"), path)
    state = ckpt.get("state_dict")
    if not isinstance(state, dict):
        raise fail(path, "a checkpoint with a state_dict", "none")
    load_state(net, state, info.get("state_prefix", ""), path)
    return net.eval(), info, kind


def checkpoint_spec(info: dict, path: str):
    """The checkpoint's ColourSpec (an older spec converted, with a one-line warning: see
    :mod:`lidarenh.preprocess.colour_convert`); bad values are one sentence naming the file."""
    from lidarenh.preprocess.colour import ColourSpec  # deferred: kornia

    spec = current_record(info, path)["spec"]
    try:
        return ColourSpec(**spec)
    except ValueError as exc:
        raise fail(path, "a valid colour spec", str(exc)) from None


def _as_lidarenh(ckpt: dict, path: str | Path) -> dict:
    """`ckpt` if it carries lidarenh metadata; the published CARN-M DIV2K state dict
    (``carn_m-div2k.pth``) wrapped as an SR checkpoint; any other file is an error."""
    info = ckpt.get("lidarenh")
    if isinstance(info, dict) and "kind" in info:
        return ckpt
    from lidarenh.nets import paper_domain  # deferred (OpenCV): for the DIV2K weights file only

    if paper_domain.is_published_carnm(ckpt):
        return paper_domain.camera_checkpoint(ckpt)
    if ckpt and all(isinstance(v, torch.Tensor) for v in ckpt.values()):
        raise fail(path, "a lidarenh checkpoint or the CARN-M DIV2K weights",
                   f"the bare weights of another network ({len(ckpt)} tensors)")
    raise fail(path, "a lidarenh checkpoint", "a checkpoint without lidarenh metadata")


def build_net(spec: dict | None, path: str | Path) -> nn.Module:
    """Instantiate ``spec = {"class_path", "init_args"}``, a network class of this package."""
    if not isinstance(spec, dict) or "class_path" not in spec:
        raise fail(path, "a network description in the checkpoint", "none")
    class_path = _current_path(spec["class_path"])
    if not class_path.startswith(TRUSTED_PACKAGE):
        raise fail(path, f"a network class under {TRUSTED_PACKAGE}*", repr(class_path))
    module_name, _, name = class_path.rpartition(".")
    try:
        cls = getattr(importlib.import_module(module_name), name)
    except (ImportError, AttributeError):
        raise fail(path, "a network class this version of lidarenh has", class_path) from None
    # a network inside a network (lidarenh.nets.scan_norm.ScanNormalized's `net`) is built first
    args = {k: build_net(v, path) if isinstance(v, dict) and "class_path" in v else v
            for k, v in spec.get("init_args", {}).items()}
    try:
        return cls(**args)
    except (TypeError, ValueError) as exc:
        raise fail(path, f"arguments {class_path} accepts", f"{exc}") from None


def _current_path(class_path: str) -> str:
    """Old checkpoints name ``lidarenh.models`` (the networks now live in ``lidarenh.nets``)."""
    old = "lidarenh.models."
    if isinstance(class_path, str) and class_path.startswith(old):
        return "lidarenh.nets." + class_path[len(old):]
    return class_path


def load_state(net: nn.Module, state: dict, prefix: str, path: str | Path) -> None:
    """Load the entries of `state` under `prefix` into `net`; every tensor must fit.

    Raises LidarEnhError naming the first entry whose shape disagrees, or the entries of `net`
    that `state` lacks.
    """
    own = net.state_dict()
    weights = {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}
    for key, value in weights.items():
        if key in own and own[key].shape != value.shape:
            raise fail(
                path,
                f"{key} of shape {tuple(own[key].shape)} for {type(net).__name__}",
                f"shape {tuple(value.shape)}",
            )
    missing = [k for k in own if k not in weights]
    if missing:
        more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
        raise fail(path, f"weights for every layer of {type(net).__name__}",
                   f"none for {missing[0]}{more}")
    net.load_state_dict({k: v for k, v in weights.items() if k in own})


def load_weights(net: nn.Module, path: str | Path) -> None:
    """Weights-only initialisation (fine-tuning) of `net` from a checkpoint or a state dict.

    Accepts a lidarenh/Lightning checkpoint (the network's weights are found under its
    ``state_prefix``) or a plain ``state_dict`` of the same network class.
    """
    ckpt = read_checkpoint(path)
    if "state_dict" in ckpt:
        prefix = ckpt.get("lidarenh", {}).get("state_prefix", "net.")
        load_state(net, ckpt["state_dict"], prefix, path)
    else:
        load_state(net, ckpt, "", path)
