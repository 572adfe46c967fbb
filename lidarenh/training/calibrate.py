"""Chroma gains of a trained colorizer, fitted on recordings it never saw.

A colorizer learns whatever predicts its target on its training recordings. Where that does not
carry to other sensors and scenes (near-IR, the a channel, follows ambient light that no lidar
return shows), its colour on a new recording is worse than grey. Each output channel is
therefore scaled by the factor ``s`` in [0, 1] with the least L1 chroma error over the valid
pixels of validation recordings (grey is 0 under the rank-normalised specs): ``s = 1`` keeps
the channel, ``s = 0`` makes it grey. The minimiser of ``sum |t - s p|`` is the median of
``t / p`` weighted by ``|p|`` (the loss is convex in ``s``), clipped to [0, 1]. The gains go
into the network (``Colorizer(chroma_gain=...)``), so every consumer (the sampler, exports,
``lidarenh colorize``, the evals) applies them.

Validation recordings must be ones the checkpoint never trained on: :func:`trained_names`
lists the recordings a run's checkpoint trained on, from its datamodule's hyper-parameters.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import torch

from lidarenh.data.datamodule import simulation_name
from lidarenh.data.split import parse_holdout
from lidarenh.preprocess.colour import AB_UNIT, pseudo_colour


def least_l1_gain(pred: np.ndarray, target: np.ndarray) -> float:
    """The s in [0, 1] that minimises ``sum |target - s * pred|`` over (N,) arrays."""
    pred, target = np.asarray(pred, np.float64), np.asarray(target, np.float64)
    moving = pred != 0
    if not moving.any():
        return 1.0  # the channel is grey already: any gain gives the same error
    ratio, weight = target[moving] / pred[moving], np.abs(pred[moving])
    order = np.argsort(ratio, kind="stable")
    ratio, weight = ratio[order], np.cumsum(weight[order])
    median = ratio[np.searchsorted(weight, 0.5 * weight[-1])]
    return float(np.clip(median, 0.0, 1.0))


def predictions(net: torch.nn.Module, spec, frames: Iterable) -> tuple[np.ndarray, np.ndarray]:
    """(C, N) predicted and target chroma (AB units) over the valid pixels of `frames`."""
    preds, targets = [], []
    for frame in frames:
        pc = pseudo_colour(frame, spec)
        with torch.inference_mode():
            pred = net(pc.net_input[None])[0]
        preds.append(pred[:, pc.valid].numpy())
        targets.append(pc.chroma[:, pc.valid].numpy())
    return np.concatenate(preds, axis=1), np.concatenate(targets, axis=1)


def fit_gains(pred: np.ndarray, target: np.ndarray) -> dict:
    """Per channel of (C, N) chroma: the gain and the mean L1 (Lab units) before, after and of
    grey."""
    gains = [least_l1_gain(p, t) for p, t in zip(pred, target, strict=True)]

    def l1(gain, c):
        return float(np.abs(target[c] - gain * pred[c]).mean() * AB_UNIT)

    return {"gains": gains,
            "l1_before": [l1(1.0, c) for c in range(len(gains))],
            "l1_after": [l1(g, c) for c, g in enumerate(gains)],
            "l1_grey": [l1(0.0, c) for c in range(len(gains))],
            "pixels": int(pred.shape[1])}


def trained_names(datamodule: dict) -> set[str]:
    """Names of the recordings a run trained on (whole or in part), from its datamodule's
    hyper-parameters: its sources, its simulations, less the recordings held out whole."""
    names = {Path(str(s.get("path", "")) if isinstance(s, dict) else str(s).rstrip("/")).name
             for s in datamodule.get("sources") or []}
    names |= {simulation_name(s) for s in datamodule.get("simulations") or []}
    if datamodule.get("simulate"):
        names.add(simulation_name(datamodule["simulate"]))
    held = parse_holdout(datamodule.get("holdout"))
    whole = {name for name, scans in held.items() if scans is None}
    return names - whole


def calibrate(net, spec, recordings: list[tuple[str, Callable[[], Iterable]]],
              progress: Callable[[str], None] = print) -> dict:
    """Fit the chroma gains of `net` on `recordings` [(name, frames factory)]."""
    preds, targets = [], []
    for name, frames in recordings:
        pred, target = predictions(net, spec, frames())
        progress(f"{name}: {pred.shape[1]} valid pixels")
        preds.append(pred)
        targets.append(target)
    fitted = fit_gains(np.concatenate(preds, axis=1), np.concatenate(targets, axis=1))
    fitted["recordings"] = [name for name, _ in recordings]
    return fitted
