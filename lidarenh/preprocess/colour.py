"""Pseudo-colour targets for colorization: colour built from a scan's other channels.

There is no camera colour for a lidar image, so the colorizer learns a colour that the sensor
itself defines. A target has the luminance the network sees (the signal image after the
paper's preprocessing) and a chroma made from near-IR (Ouster's ambient channel) and
reflectivity, so colour carries information that signal alone shows only indirectly.

One spec version is current (:data:`CURRENT_VERSION`, 5): every behaviour below is a setting
of a :class:`ColourSpec`, and a stored spec names all of them. Specs of older lidarenh
versions (1-4, and colorizers that ranked their input inside the network) are turned into it
by :mod:`lidarenh.preprocess.colour_convert` (``lidarenh convert-spec``); the code here reads
the current version only. Named presets (``spec: lab2`` / ``lab`` / ``rgb`` ... in YAML,
:data:`SPECS`):

- ``"lab2"`` (``normalise: rank``): made to be comparable across sensors and scenes. L is the
  luminance channel as the sampler sees it (``exposure: paper``: the paper's 8-bit scaling +
  CLAHE + gamma; ``"lab2-auto"``, ``exposure: auto``: a percentile gain and gamma of the kind
  ouster-sdk's AutoExposure applies). a / b are near-IR / reflectivity normalised per scan by
  PERCENTILES: a pixel's a is its near-IR percentile within the scan (0 % -> -chroma, 50 % ->
  0, 100 % -> +chroma), b likewise for reflectivity. A sunny street and a dark lab then span
  the same colour range with the same distribution (uniform, mean grey).
- ``"lab2-rank"``: the lab2 target; the network sees each return's rank of L within the scan
  (``net_input: luminance_rank``), the same for any gain, gamma or exposure.
- ``"lab3-range"``: the lab2 target; the network sees each return's rank of signal x
  max(range, near_field_m)^2 instead of L (``net_input: range_rank``, ``near_field: fixed``,
  :mod:`lidarenh.preprocess.colour_input`).
- ``"lab4-range"``: as lab3-range, with each scan's near field measured on the scan itself
  (``near_field: estimated``; a simulation whose signal follows 1/range^2 at every range gets
  about 0 m, the real OS0s here 2-4 m).
- ``"lab"`` (``normalise: mad``): CIE Lab with L = preprocessed luminance channel, a = near-IR
  contrast, b = reflectivity contrast. "Contrast" is the robust z-score of log(1 + x) over the
  scan's valid pixels (median and 1.4826 x MAD), squashed as ``chroma * tanh(z / softness)``,
  so a pixel brighter than the scan's typical near-IR is red, darker is green; more
  reflective than typical is yellow, less is blue.
- ``"rgb"``: a false-colour composite R = luminance channel, G = near-IR, B = reflectivity
  (each preprocessed like signal); its Lab chroma is the target, its luminance is replaced by
  the input luminance so that every spec predicts chroma for the given L.

Frames without a signal channel (the low-bandwidth Ouster profile, e.g. the city recording)
use ``fallback_luminance`` (reflectivity by default) as luminance. Then the b chroma of the
"lab" spec is a function of the input: report the a channel alone for such frames, or set
``fallback_luminance=None`` to reject them.

Tensors: luminance (1, H, W) float32 in [0, 1] = L / 100; chroma (2, H, W) float32 = Lab
(a, b) / :data:`AB_UNIT`; valid (H, W) bool. Conversions use kornia.color.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import torch
from kornia.color import lab_to_rgb, rgb_to_lab

from lidarenh.errors import LidarEnhError
from lidarenh.preprocess.colour_convert import CURRENT_VERSION
from lidarenh.preprocess.colour_input import network_input, rank_contrast
from lidarenh.preprocess.paper import DEFAULT_GAMMA, P_THRESH, preprocess_signal

AB_UNIT = 128.0  # chroma tensors hold Lab a, b divided by this (Lab a, b lie in [-128, 127])
CHANNEL_NAMES = ("signal", "near_ir", "reflectivity")
EXPOSURES = ("paper", "auto")
NORMALISATIONS = ("mad", "rank")
NET_INPUTS = ("luminance", "luminance_rank", "range_rank")
NEAR_FIELDS = ("fixed", "estimated")


@dataclass(frozen=True)
class ColourSpec:
    """How a pseudo-colour target is made from a scan's channels.

    Attributes:
        kind: "lab" (L = luminance, a = near-IR contrast, b = reflectivity contrast) or
            "rgb" (chroma of the composite R = luminance, G = near-IR, B = reflectivity).
        luminance: channel shown to the network as L.
        fallback_luminance: channel used as L when `luminance` is absent; None rejects such
            frames with a LidarEnhError.
        chroma: "lab" only: peak |a|, |b| in Lab units (tanh saturates towards it).
        softness: "lab" only: z-score that gives tanh(1) = 76 % of the peak chroma.
        p_thresh: the paper's CLAHE threshold for the preprocessing of every channel.
        gamma: the paper's gamma for the preprocessing of every channel.
        version: :data:`CURRENT_VERSION`; another is a ValueError that names the converter.
        exposure: how L is made: "paper" (:func:`preprocess_signal`) or "auto" (percentile
            gain to [0, 1] then ``x ** auto_gamma``, see :func:`auto_exposure`).
        normalise: "lab" only: "mad" (robust z-score, tanh) or "rank" (each pixel's
            percentile within the scan, see :func:`rank_contrast`).
        percentiles: "auto" exposure: the (low, high) percentiles of the valid pixels that
            map to 0 and 1.
        auto_gamma: "auto" exposure's gamma (0.5 = square root, as ouster-sdk shows near-IR).
        net_input: what the network sees (:mod:`lidarenh.preprocess.colour_input`):
            "luminance" (L), "luminance_rank" (each return's rank of L within the scan) or
            "range_rank" (each return's rank of signal x max(range, near_field_m)^2, or of the
            fallback channel as it is).
        near_field_m: "range_rank": range under which the signal stops growing as 1/range^2
            (with ``near_field="estimated"``: the value for a scan too small to measure it).
        near_field: "fixed" (`near_field_m` for every scan) or "estimated" (each scan's own,
            :func:`lidarenh.preprocess.colour_input.estimate_near_field_m`, so a simulation
            without a near field and a real OS0 with one are both corrected by their own law).
    """

    kind: str = "lab"
    luminance: str = "signal"
    fallback_luminance: str | None = "reflectivity"
    chroma: float = 60.0
    softness: float = 2.0
    p_thresh: int = P_THRESH
    gamma: float = DEFAULT_GAMMA
    version: int = CURRENT_VERSION
    exposure: str = "paper"
    normalise: str = "mad"
    percentiles: tuple[float, float] = (2.0, 98.0)
    auto_gamma: float = 0.5
    net_input: str = "luminance"
    near_field_m: float = 0.0
    near_field: str = "fixed"

    def __post_init__(self) -> None:
        if self.version != CURRENT_VERSION:
            raise ValueError(f"ColourSpec: expected version {CURRENT_VERSION}, found "
                             f"{self.version!r} (lidarenh convert-spec turns older specs into it)")
        if self.near_field not in NEAR_FIELDS:
            raise ValueError(f"ColourSpec.near_field: expected one of {NEAR_FIELDS}, found "
                             f"{self.near_field!r}")
        if self.net_input not in NET_INPUTS or not 0.0 <= float(self.near_field_m) < 1e3:
            raise ValueError(f"ColourSpec: expected net_input in {NET_INPUTS} and near_field_m "
                             f"in [0, 1000), found {self.net_input!r}, {self.near_field_m!r}")
        if self.kind not in ("lab", "rgb"):
            raise ValueError(f"ColourSpec.kind: expected 'lab' or 'rgb', found {self.kind!r}")
        if self.exposure not in EXPOSURES or self.normalise not in NORMALISATIONS:
            raise ValueError(
                f"ColourSpec: expected exposure in {EXPOSURES} and normalise in "
                f"{NORMALISATIONS}, found {self.exposure!r} and {self.normalise!r}"
            )
        lo, hi = (float(v) for v in self.percentiles)
        if not 0.0 <= lo < hi <= 100.0:
            raise ValueError(f"ColourSpec.percentiles: expected 0 <= low < high <= 100, "
                             f"found {self.percentiles}")
        object.__setattr__(self, "percentiles", (lo, hi))  # YAML / checkpoints give lists
        for name in (self.luminance, self.fallback_luminance):
            if name is not None and name not in CHANNEL_NAMES:
                raise ValueError(
                    f"ColourSpec: expected a channel in {CHANNEL_NAMES}, found {name!r}"
                )


SPECS: dict[str, ColourSpec] = {
    "lab": ColourSpec(kind="lab"),
    "rgb": ColourSpec(kind="rgb"),
    "lab2": ColourSpec(kind="lab", normalise="rank"),
    "lab2-auto": ColourSpec(kind="lab", normalise="rank", exposure="auto"),
    # the lab2 target; the network sees the ranks of L (any gain or exposure: the same input)
    "lab2-rank": ColourSpec(kind="lab", normalise="rank", net_input="luminance_rank"),
    # the lab2 target; the network sees range-corrected signal ranks
    "lab3-range": ColourSpec(kind="lab", normalise="rank", net_input="range_rank",
                             near_field_m=5.0),
    # as lab3-range, the near field measured on each scan (5 m where it cannot be)
    "lab4-range": ColourSpec(kind="lab", normalise="rank", net_input="range_rank",
                             near_field_m=5.0, near_field="estimated"),
}


def describe_spec(spec: str | ColourSpec) -> str:
    """One paragraph saying how the spec makes L and the target (stored in checkpoints)."""
    spec = resolve_spec(spec)
    if spec.exposure == "paper":
        lum = (f"L = {spec.luminance} (else {spec.fallback_luminance}) after the paper's "
               f"preprocessing (99th-percentile 8-bit scale, CLAHE, gamma {spec.gamma}, "
               f"p_thresh {spec.p_thresh})")
    else:
        lum = (f"L = {spec.luminance} (else {spec.fallback_luminance}) auto-exposed: "
               f"percentiles {spec.percentiles} -> [0, 1], then ** {spec.auto_gamma}")
    if spec.kind == "rgb":
        chroma = "chroma of the composite R = L channel, G = near-IR, B = reflectivity"
    elif spec.normalise == "mad":
        chroma = (f"a / b = {spec.chroma} tanh(z / {spec.softness}), z = robust z-score "
                  f"(median, 1.4826 MAD) of log(1 + near-IR / reflectivity) over the scan")
    else:
        chroma = (f"a / b = each pixel's percentile rank of near-IR / reflectivity within "
                  f"the scan, 0..100 % -> -{spec.chroma} .. +{spec.chroma} Lab (linear)")
    seen = ""
    if spec.net_input == "luminance_rank":
        seen = "; the network sees each return's rank of L within the scan (8-bit levels)"
    if spec.net_input == "range_rank":
        r0, measured = f"{spec.near_field_m} m", ""
        if spec.near_field == "estimated":
            r0 = "r0"
            measured = (f", r0 the scan's own near field measured on neighbouring returns "
                        f"({spec.near_field_m} m when too few)")
        seen = (f"; the network sees each return's rank within the scan of {spec.luminance} x "
                f"max(range, {r0})^2{measured} (of {spec.fallback_luminance} as it is)")
    return f"colour spec version {spec.version}: {lum}; {chroma}{seen}."


@dataclass
class PseudoColour:
    """A pseudo-colour target of one scan (see the module docstring for units)."""

    luminance: torch.Tensor  # (1, H, W) float32 in [0, 1]
    chroma: torch.Tensor  # (2, H, W) float32, Lab (a, b) / AB_UNIT
    valid: torch.Tensor  # (H, W) bool
    luminance_channel: str  # which channel gave L ("signal", or the fallback)
    net_input: torch.Tensor | None = None  # (1, H, W) what the network sees (colour_input)

    @property
    def rgb(self) -> torch.Tensor:
        """(3, H, W) float32 sRGB in [0, 1]; black where invalid."""
        return compose_rgb(self.luminance, self.chroma) * self.valid


def resolve_spec(spec: str | ColourSpec) -> ColourSpec:
    """A ColourSpec from a spec or its name in :data:`SPECS`."""
    if isinstance(spec, ColourSpec):
        return spec
    if spec not in SPECS:
        raise ValueError(f"unknown colour spec {spec!r}: expected one of {', '.join(SPECS)}")
    return SPECS[spec]


def compose_rgb(luminance: torch.Tensor, chroma: torch.Tensor) -> torch.Tensor:
    """sRGB from luminance and chroma tensors, keeping the luminance exactly as given.

    Args:
        luminance: (..., 1, H, W) in [0, 1] (L / 100).
        chroma: (..., 2, H, W) Lab (a, b) / AB_UNIT.

    Returns:
        (..., 3, H, W) sRGB in [0, 1] (out-of-gamut colours are clipped).
    """
    lab = torch.cat([luminance * 100.0, chroma * AB_UNIT], dim=-3)
    return lab_to_rgb(lab, clip=True)


def robust_contrast(image: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Robust z-score of log(1 + image) over the valid pixels; 0 where invalid.

    Args:
        image: (H, W) float, non-negative sensor units.
        valid: (H, W) bool.

    Returns:
        (H, W) float32, unitless (about N(0, 1) for the scan's typical pixels).
    """
    log = np.log1p(np.maximum(image.astype(np.float32), 0.0))
    if not valid.any():
        return np.zeros_like(log)
    centre = float(np.median(log[valid]))
    spread = 1.4826 * float(np.median(np.abs(log[valid] - centre)))
    # A flat channel (spread 0) has no contrast to show: zero chroma, not a division by zero.
    z = (log - centre) / spread if spread > 1e-6 else np.zeros_like(log)
    return np.where(valid, z, 0.0).astype(np.float32)


def auto_exposure(image: np.ndarray, valid: np.ndarray, percentiles: tuple[float, float],
                  gamma: float) -> np.ndarray:
    """Percentile gain and gamma, as a viewer's auto-exposure shows an intensity image.

    Args:
        image: (H, W) float, non-negative sensor units.
        valid: (H, W) bool.
        percentiles: (low, high) percentiles of the valid pixels that map to 0 and 1.
        gamma: exponent applied after the gain (0.5 brightens dark pixels).

    Returns:
        (H, W) float32 in [0, 1], 0 where invalid.
    """
    values = np.maximum(image.astype(np.float32), 0.0)
    if not valid.any():
        return np.zeros_like(values)
    lo, hi = np.percentile(values[valid], percentiles)
    scaled = np.clip((values - lo) / max(float(hi - lo), 1e-6), 0.0, 1.0) ** gamma
    return np.where(valid, scaled, 0.0).astype(np.float32)


def luminance_image(image: np.ndarray, valid: np.ndarray, spec: str | ColourSpec) -> np.ndarray:
    """The network input L of a luminance channel under `spec`.

    Args:
        image: (H, W) float32 sensor units (signal photons, or the fallback channel).
        valid: (H, W) bool, pixels with a return.

    Returns:
        (H, W) float32 in [0, 1] (L / 100), 0 where invalid.
    """
    spec = resolve_spec(spec)
    if spec.exposure == "auto":
        return auto_exposure(image, valid, spec.percentiles, spec.auto_gamma)
    prep = preprocess_signal(image, valid, p_thresh=spec.p_thresh, gamma=spec.gamma)
    return prep.astype(np.float32) / 255.0


def _channels(source) -> tuple[dict[str, np.ndarray], np.ndarray | None, str]:
    """(channel images present, range or None, source name) of a LidarFrame or a mapping."""
    if isinstance(source, Mapping):
        get, name = source.get, str(source.get("source", "channels"))
    else:
        get, name = (lambda key: getattr(source, key, None)), source.source or "frame"
    channels = {}
    for key in CHANNEL_NAMES:
        image = get(key)
        if image is not None:
            channels[key] = np.asarray(image, dtype=np.float32)
    rng = get("range")
    return channels, (None if rng is None else np.asarray(rng, dtype=np.float32)), name


def pseudo_colour(frame_or_channels, spec: str | ColourSpec = "lab") -> PseudoColour:
    """Build the pseudo-colour target of one scan.

    Args:
        frame_or_channels: a LidarFrame, or a mapping with (H, W) arrays under "signal",
            "near_ir", "reflectivity" (float32 sensor units) and optionally "range" (metres,
            0 = no return; without it a pixel is valid where the luminance channel is > 0).
        spec: a :class:`ColourSpec` or the name of one in :data:`SPECS`.

    Returns:
        :class:`PseudoColour` with luminance (1, H, W), chroma (2, H, W), valid (H, W).

    Raises:
        LidarEnhError: the scan lacks near-IR or reflectivity, or lacks the luminance channel
            and the spec has no fallback.
    """
    spec = resolve_spec(spec)
    channels, rng, name = _channels(frame_or_channels)
    lum_name = spec.luminance
    if lum_name not in channels:
        lum_name = spec.fallback_luminance
    needed = {lum_name or spec.luminance, "near_ir", "reflectivity"}
    missing = sorted(needed - set(channels))
    if missing or lum_name is None:
        have = ", ".join(channels) or "no intensity channel"
        raise LidarEnhError(
            f"{name}: expected {', '.join(sorted(needed))} for the {spec.kind!r} pseudo-colour, "
            f"found {have}"
        )
    lum = channels[lum_name]
    valid = rng > 0 if rng is not None else lum > 0
    prep = {"p_thresh": spec.p_thresh, "gamma": spec.gamma}
    luminance = luminance_image(lum, valid, spec)

    if spec.kind == "lab":
        ab = [lab_contrast(channels[c], valid, spec) for c in ("near_ir", "reflectivity")]
        chroma = torch.from_numpy(np.stack(ab).astype(np.float32) / AB_UNIT)
    else:
        order = (lum_name, "near_ir", "reflectivity")  # R, G, B
        composite = np.stack([preprocess_signal(channels[c], valid, **prep) for c in order])
        composite = composite.astype(np.float32) / 255.0
        chroma = rgb_to_lab(torch.from_numpy(composite))[1:] / AB_UNIT
    valid_t = torch.from_numpy(valid)
    seen = network_input(spec, lum_name, lum, rng, valid, luminance)
    return PseudoColour(
        luminance=torch.from_numpy(luminance)[None],
        chroma=chroma * valid_t,
        valid=valid_t,
        luminance_channel=lum_name,
        net_input=torch.from_numpy(seen)[None],
    )


def lab_contrast(image: np.ndarray, valid: np.ndarray, spec: ColourSpec) -> np.ndarray:
    """(H, W) float32 Lab a or b (Lab units) of one channel under a "lab" spec."""
    if spec.normalise == "rank":
        return spec.chroma * rank_contrast(image, valid)
    return spec.chroma * np.tanh(robust_contrast(image, valid) / spec.softness)


def colourfulness(rgb: torch.Tensor, valid: torch.Tensor | None = None) -> torch.Tensor:
    """Hasler & Suesstrunk (2003) colourfulness of sRGB images, over the valid pixels.

    M = sqrt(std_rg^2 + std_yb^2) + 0.3 sqrt(mean_rg^2 + mean_yb^2) with rg = R - G and
    yb = (R + G) / 2 - B on the 0..255 scale; 0 for a grey image, ~100+ for vivid ones.

    Args:
        rgb: (B, 3, H, W) float in [0, 1].
        valid: (B, H, W) or (B, 1, H, W) bool; default all pixels.

    Returns:
        (B,) float32.
    """
    if rgb.ndim != 4 or rgb.shape[1] != 3:
        raise ValueError(f"colourfulness: expected (B, 3, H, W), found {tuple(rgb.shape)}")
    r, g, b = (rgb.float() * 255.0).unbind(1)  # each (B, H, W)
    rg, yb = r - g, 0.5 * (r + g) - b
    w = torch.ones_like(rg) if valid is None else valid.reshape(rg.shape).float()
    n = w.sum(dim=(1, 2)).clamp_min(1.0)

    def mean_std(x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean = (x * w).sum(dim=(1, 2)) / n
        var = ((x - mean[:, None, None]) ** 2 * w).sum(dim=(1, 2)) / n
        return mean, var.sqrt()

    (m_rg, s_rg), (m_yb, s_yb) = mean_std(rg), mean_std(yb)
    return (s_rg**2 + s_yb**2).sqrt() + 0.3 * (m_rg**2 + m_yb**2).sqrt()
