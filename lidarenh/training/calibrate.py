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

A network whose input is itself a rank (range-rank or rank input) may also take part of a
channel from that rank: the output becomes ``g * ((1 - w) * p + w * peak * c)``, with ``c``
the input's rank contrast (:func:`lidarenh.nets.colorizer.input_contrast`) and ``peak`` the
spec's chroma, ``w`` on a grid of `MIX_STEPS` in [0, 1] and ``g`` the least-L1 gain of each
mix (:func:`fit_mixes`). Under the lab2 target b IS the reflectivity rank, so where the
input's rank predicts it better than the network on the validation recordings, b comes from
the input; the network's part keeps its gain.

Either fit pools every validation pixel (``objective="pooled"``, the least mean L1), or takes
the worst recording (``objective="worst"``, :func:`fit_worst_case`): each channel's pair of
coefficients (network, input rank) on a grid of `MIX_STEPS` is the one whose largest L1 over
grey, recording by recording, is least. A channel kept only where it helps on every validation
recording (each a sensor and scene of its own) is one that can be trusted on an unseen one; a
channel that one validation scene contradicts stays grey.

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
from lidarenh.nets.colorizer import input_contrast
from lidarenh.preprocess.colour import AB_UNIT, pseudo_colour
from lidarenh.preprocess.colour_input import sees_luminance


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


MIX_STEPS = 20  # w = 0, 1/20, ..., 1
OBJECTIVES = ("pooled", "worst")  # the L1 of all validation pixels, of the worst recording


def predictions(net: torch.nn.Module, spec, frames: Iterable) -> tuple[np.ndarray, ...]:
    """(C, N) predicted and target chroma (AB units) and (N,) the input's rank contrast over
    the valid pixels of `frames`."""
    preds, targets, contrasts = [], [], []
    for frame in frames:
        pc = pseudo_colour(frame, spec)
        with torch.inference_mode():
            pred = net(pc.net_input[None])[0]
            contrast = input_contrast(pc.net_input[None][:, :1])[0, 0]
        preds.append(pred[:, pc.valid].numpy())
        targets.append(pc.chroma[:, pc.valid].numpy())
        contrasts.append(contrast[pc.valid].numpy())
    return (np.concatenate(preds, axis=1), np.concatenate(targets, axis=1),
            np.concatenate(contrasts))


def fit_mixes(pred: np.ndarray, target: np.ndarray, rule: np.ndarray) -> tuple[list, list]:
    """Per channel of (C, N) chroma, the (gain on the network, weight on `rule`) pair
    ``(g (1 - w), g w)`` of the least-L1 ``g ((1 - w) pred + w rule)`` over w on the grid
    (ties: the smaller w) and g by :func:`least_l1_gain`; `rule` is (N,) chroma units."""
    gains, weights = [], []
    for p, t in zip(pred, target, strict=True):
        best = None
        for w in np.linspace(0.0, 1.0, MIX_STEPS + 1):
            mix = (1.0 - w) * p + w * rule
            g = least_l1_gain(mix, t)
            cost = float(np.abs(t - g * mix).mean())
            if best is None or cost < best[0] - 1e-12:
                best = (cost, g * (1.0 - w), g * w)
        gains.append(float(best[1]))
        weights.append(float(best[2]))
    return gains, weights


def fit_gains(pred: np.ndarray, target: np.ndarray, rule: np.ndarray | None = None) -> dict:
    """Per channel of (C, N) chroma: the gain (and, given the input's (N,) `rule` chroma, the
    weight of the rule, ``input_weight``: :func:`fit_mixes`) and the mean L1 (Lab units)
    before, after and of grey."""
    if rule is None:
        gains = [least_l1_gain(p, t) for p, t in zip(pred, target, strict=True)]
        weights = [0.0] * len(gains)
    else:
        gains, weights = fit_mixes(pred, target, rule)
    return fit_record(pred, target, rule, gains, weights)


def fit_record(pred: np.ndarray, target: np.ndarray, rule: np.ndarray | None, gains: list,
               weights: list) -> dict:
    """The calibration record of per-channel `gains` (on the network's (C, N) chroma `pred`)
    and `weights` (on the input's (N,) `rule` chroma; None: gains alone): the mean L1 (Lab
    units) against `target` before, after and of grey, and the pixel count."""
    ones, zeros = [1.0] * len(gains), [0.0] * len(gains)
    fitted = {"gains": gains,
              "l1_before": _l1(ones, zeros, pred, target, rule),
              "l1_after": _l1(gains, weights, pred, target, rule),
              "l1_grey": _l1(zeros, zeros, pred, target, rule),
              "pixels": int(pred.shape[1])}
    if rule is not None:
        fitted["input_weight"] = weights  # of the rule's chroma
    return fitted


def _l1(gains: list, weights: list, pred, target, rule) -> list[float]:
    """Per channel, the mean L1 (Lab units) of ``gain * pred + weight * rule`` (`rule` None:
    no rule term) against `target`, (C, N) chroma."""
    return [_channel_l1(gain, weight, pred[c], target[c], rule)
            for c, (gain, weight) in enumerate(zip(gains, weights, strict=True))]


def _channel_l1(gain: float, weight: float, pred, target, rule) -> float:
    """The mean L1 (Lab units) of ``gain * pred + weight * rule`` against `target`, (N,)."""
    colour = gain * pred + (0.0 if rule is None else weight * rule)
    return float(np.abs(target - colour).mean() * AB_UNIT)


def fit_worst_case(preds: list[np.ndarray], targets: list[np.ndarray],
                   rules: list[np.ndarray] | None = None) -> tuple[list, list, list]:
    """Per channel, the (network, rule) coefficients ``(alpha, beta)``, ``alpha + beta <= 1``,
    on the grid of step ``1 / MIX_STEPS`` (``beta = 0`` without `rules`) whose largest ratio
    ``mean |t - alpha p - beta rule| / mean |t|`` over the recordings is least (ties: the
    first in the order alpha + beta, so grey wins a tie), and that ratio.

    Args:
        preds, targets: per recording (C, N_k) chroma; rules: per recording (N_k,) chroma of
            the input's rank, or None (gains alone).

    Returns:
        (C,) network coefficients (the gains), (C,) rule coefficients (the input weights) and
        (C,) worst ratios.
    """
    steps = np.arange(MIX_STEPS + 1) / MIX_STEPS
    pairs = [(a, b) for total in range(MIX_STEPS + 1) for a, b in
             ((steps[total - k], steps[k]) for k in range(total + 1))
             if rules is not None or b == 0.0]
    gains, weights, worst = [], [], []
    rules = rules or [None] * len(preds)
    for c in range(preds[0].shape[0]):
        grey = [max(_channel_l1(0.0, 0.0, p[c], t[c], r), 1e-12)
                for p, t, r in zip(preds, targets, rules, strict=True)]
        best = None
        for a, b in pairs:
            ratio = max(_channel_l1(a, b, p[c], t[c], r) / g
                        for p, t, r, g in zip(preds, targets, rules, grey, strict=True))
            if best is None or ratio < best[0] - 1e-12:
                best = (ratio, float(a), float(b))
        worst.append(best[0])
        gains.append(best[1])
        weights.append(best[2])
    return gains, weights, worst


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



def ranks_seen(net, spec) -> bool:
    """Whether `net` under `spec` sees ranks (range or luminance ranks): its input's rank
    contrast can then take part in its chroma."""
    return not sees_luminance(spec)


def calibrate(net, spec, recordings: list[tuple[str, Callable[[], Iterable]]],
              progress: Callable[[str], None] = print, mix: bool = False,
              objective: str = "pooled") -> dict:
    """Fit the chroma gains of `net` on `recordings` [(name, frames factory)]; with `mix`
    (a network that :func:`ranks_seen`), also the weights of its input's rank contrast.
    `objective`: "pooled" (least L1 over all their pixels) or "worst" (least L1 over grey on
    the worst recording, :func:`fit_worst_case`)."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective {objective!r}: expected one of {', '.join(OBJECTIVES)}")
    preds, targets, contrasts = [], [], []
    for name, frames in recordings:
        pred, target, contrast = predictions(net, spec, frames())
        progress(f"{name}: {pred.shape[1]} valid pixels")
        preds.append(pred)
        targets.append(target)
        contrasts.append(contrast)
    rule, peak = None, float(spec.chroma) / AB_UNIT  # the lab2 target's chroma of rank 1
    if mix:
        if not ranks_seen(net, spec):
            raise ValueError("an input mix needs a network that sees ranks")
        rule = np.concatenate(contrasts) * peak
    pred, target = np.concatenate(preds, axis=1), np.concatenate(targets, axis=1)
    if objective == "pooled":
        fitted = fit_gains(pred, target, rule)
    else:
        rules = [c * peak for c in contrasts] if mix else None
        gains, weights, worst = fit_worst_case(preds, targets, rules)
        fitted = fit_record(pred, target, rule, gains, weights)
        fitted["worst_ratio"] = worst
        fitted["recording_l1"] = {
            name: _l1(gains, weights, p, t, r)
            for (name, _), p, t, r in zip(recordings, preds, targets, rules or [None] * len(preds),
                                          strict=True)}
    fitted["objective"] = objective
    if mix:  # Colorizer(input_chroma=...) multiplies the contrast itself
        fitted["input_chroma"] = [w * peak for w in fitted["input_weight"]]
    fitted["recordings"] = [name for name, _ in recordings]
    return fitted
