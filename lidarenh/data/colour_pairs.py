"""Colorization pairs: (luminance, pseudo-colour chroma) crops of prepared scans.

The target is built on the FULL scan (:func:`lidarenh.preprocess.colour.pseudo_colour`) and
then cropped, so a training crop and a full validation scan see the same colour for the same
pixel (the contrast statistics and CLAHE tiles are the scan's, not the crop's). Targets are
cached per worker process: building one costs ~20 ms per 128 x 1024 scan.

:class:`ColourDataModule` is :class:`lidarenh.data.datamodule.LidarImageDataModule` with
:meth:`make_dataset` returning :class:`ColourPairs`, and :attr:`mean_chroma`, the mean
training chroma the "mean colour" baseline predicts everywhere.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from lidarenh.data.datamodule import LidarImageDataModule, default_store_dir
from lidarenh.data.datasets import ScanCrops
from lidarenh.data.frame_pairs import PairMatches, posed_pairs, window_matches
from lidarenh.data.store import PreparedStore, ScanRef
from lidarenh.errors import LidarEnhError
from lidarenh.preprocess.colour import (
    CHANNEL_NAMES,
    ColourSpec,
    PseudoColour,
    luminance_image,
    pseudo_colour,
    resolve_spec,
)
from lidarenh.preprocess.colour_input import luminance_ranks, network_input

CACHE_SCANS = 512  # targets kept per worker (~1.5 MB each at 128 x 1024)


@dataclass(frozen=True)
class LuminanceAugment:
    """Training-time changes of the network input L only (the target stays as it is).

    A sensor of another gain, exposure or noise level shows the same scene with another L;
    drawing these per crop teaches the colorizer not to read colour from L's absolute level.

    Attributes:
        gain: (low, high) range of a factor on L (uniform), clipped to [0, 1] after.
        gamma: (low, high) range of an exponent on L (log-uniform).
        noise: (low, high) range of the standard deviation of Gaussian noise added to L.
        fallback_rate: share of crops whose L is the spec's fallback luminance channel
            (reflectivity) instead of signal, as for a low-bandwidth profile without signal.
    """

    gain: tuple[float, float] = (0.7, 1.3)
    gamma: tuple[float, float] = (0.7, 1.4)
    noise: tuple[float, float] = (0.0, 0.04)
    fallback_rate: float = 0.0

    def apply(self, luminance: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """(h, w, 1) float32 L in [0, 1] -> augmented copy (0 where `mask` is False)."""
        draw = torch.rand(4).numpy()  # torch's RNG: seeded per DataLoader worker
        gain = self.gain[0] + draw[0] * (self.gain[1] - self.gain[0])
        lo, hi = np.log(self.gamma[0]), np.log(self.gamma[1])
        gamma = float(np.exp(lo + draw[1] * (hi - lo)))
        sigma = self.noise[0] + draw[2] * (self.noise[1] - self.noise[0])
        noise = sigma * torch.randn(luminance.shape).numpy()
        out = np.clip(np.clip(luminance * gain, 0.0, 1.0) ** gamma + noise, 0.0, 1.0)
        return (out * mask).astype(np.float32)


def luminance_augment(value: LuminanceAugment | dict | bool | None) -> LuminanceAugment | None:
    """A LuminanceAugment from YAML (a mapping, true for the defaults, false / null for none)."""
    if value is None or value is False:
        return None
    if value is True:
        return LuminanceAugment()
    if isinstance(value, LuminanceAugment):
        return value
    return LuminanceAugment(**{k: tuple(v) if isinstance(v, list) else v
                               for k, v in dict(value).items()})


class ColourPairs(ScanCrops):
    """Pseudo-colour samples of prepared scans, cropped (wrapping in azimuth) and flipped.

    Each sample is a dict:
        ``luminance`` (1, h, w) float32 in [0, 1]: L (the network input unless the spec
        says otherwise);
        ``net_input`` (1, h, w) float32: only for a spec whose net_input is not "luminance"
        (:mod:`lidarenh.preprocess.colour_input`);
        ``chroma`` (2, h, w) float32: Lab (a, b) / 128 target, 0 where invalid;
        ``mask`` (1, h, w) bool: True where the scan has a return;
        ``source`` (str), ``index`` (int), ``recording`` (str): where the scan came from.

    Args:
        spec: colour spec name or :class:`ColourSpec` (see lidarenh.preprocess.colour).
        multiple: full scans are trimmed to this (row, column) multiple.
        augment: training-time changes of L (:class:`LuminanceAugment`); None for none.
        Others: see :class:`lidarenh.data.datasets.ScanCrops`.
    """

    def __init__(
        self,
        stores: Sequence[PreparedStore],
        scans: Sequence[tuple[int, ScanRef]],
        spec: str | ColourSpec = "lab",
        *,
        crop: tuple[int, int] | None = None,
        flip: bool = False,
        repeats: int = 1,
        multiple: tuple[int, int] = (1, 1),
        min_crop_valid: float = 0.05,
        augment: LuminanceAugment | None = None,
    ) -> None:
        super().__init__(stores, scans, crop=crop, flip=flip, repeats=repeats,
                         multiple=multiple, min_crop_valid=min_crop_valid)
        self.spec = spec
        self.augment = augment
        self._net_input = resolve_spec(spec).net_input  # not "luminance": batches carry it
        self._cache: dict[tuple[int, ScanRef], PseudoColour] = {}
        self._fallback: dict[tuple[int, ScanRef], np.ndarray | None] = {}
        for s, rec_id in sorted({(s, ref.recording) for s, ref in self.scans}):
            rec = self.stores[s].recording(rec_id)
            for needed in ("near_ir", "reflectivity"):
                if needed not in rec.channels:
                    raise LidarEnhError(
                        f"{rec.source}: expected near_ir and reflectivity for colour targets, "
                        f"found {', '.join(rec.channels)}"
                    )

    def target(self, s: int, ref: ScanRef) -> PseudoColour:
        """The pseudo-colour target of a full scan (cached)."""
        key = (s, ref)
        if key not in self._cache:
            store = self.stores[s]
            rec = store.recording(ref.recording)
            channels = {c: np.asarray(store.image(ref, c))
                        for c in ("range", *CHANNEL_NAMES) if c in rec.channels}
            channels["source"] = rec.source
            if len(self._cache) >= CACHE_SCANS:
                self._cache.pop(next(iter(self._cache)))
            self._cache[key] = pseudo_colour(channels, self.spec)
        return self._cache[key]

    def fallback_luminance(self, s: int, ref: ScanRef) -> tuple | None:
        """((H, W, 1) L, (H, W, 1) network input) of the spec's fallback channel for a scan
        that has signal (cached); None when the scan already uses it or the spec has none."""
        key = (s, ref)
        if key not in self._fallback:
            spec = resolve_spec(self.spec)
            store, pc = self.stores[s], self.target(s, ref)
            pair = None
            if spec.fallback_luminance and pc.luminance_channel != spec.fallback_luminance:
                image = np.asarray(store.image(ref, spec.fallback_luminance), np.float32)
                valid = pc.valid.numpy()
                lum = luminance_image(image, valid, spec)
                seen = network_input(spec, spec.fallback_luminance, image, None, valid, lum)
                pair = lum[..., None], seen[..., None]
            self._fallback[key] = pair
        return self._fallback[key]

    def draw_fallback(self) -> bool:
        """Whether this sample's L is the fallback channel (a training augmentation)."""
        rate = 0.0 if self.augment is None else self.augment.fallback_rate
        return rate > 0 and bool(torch.rand(()) < rate)

    def input_luminance(self, s: int, ref: ScanRef, pc: PseudoColour,
                        fallback: bool = False) -> tuple:
        """((H, W, 1) float32 L, (H, W, 1) network input) of a full scan: the target's, or
        with `fallback` the fallback channel's where the scan has one."""
        if fallback:
            pair = self.fallback_luminance(s, ref)
            if pair is not None:
                return pair
        return pc.luminance.numpy().transpose(1, 2, 0), pc.net_input.numpy().transpose(1, 2, 0)

    def frame_images(self, s: int, ref: ScanRef, fallback: bool, suffix: str = "") -> dict:
        """The full-scan (H, W, k) arrays of one sample's frame, keys ending in `suffix`."""
        pc = self.target(s, ref)
        lum, seen = self.input_luminance(s, ref, pc, fallback)  # (H, W, 1) each
        images = {
            "luminance": lum,
            "chroma": pc.chroma.numpy().transpose(1, 2, 0),  # (H, W, 2)
            "mask": pc.valid.numpy()[..., None],  # (H, W, 1)
        }
        if self._net_input == "range_rank":
            images["net_input"] = seen
        return {k + suffix: v for k, v in images.items()}

    def finish(self, images: dict, s: int, ref: ScanRef, suffixes: Sequence[str] = ("",)) -> dict:
        """Cut (h, w, k) arrays -> the sample: L augmented (one gain and gamma for all the
        frames), ranks of L where the spec's network sees them, (k, h, w) tensors."""
        if self.augment is not None:  # ranks are the same for any gain or gamma of L
            lum = np.concatenate([images[f"luminance{x}"] for x in suffixes], axis=-1)
            mask = np.concatenate([images[f"mask{x}"] for x in suffixes], axis=-1)
            lum = self.augment.apply(lum, mask)
            for i, x in enumerate(suffixes):
                images[f"luminance{x}"] = lum[..., i : i + 1]
        if self._net_input == "luminance_rank":  # the ranks of the L it gets, within the crop
            for x in suffixes:
                lum = images[f"luminance{x}"][..., 0]
                images[f"net_input{x}"] = luminance_ranks(lum)[..., None]
        out = {k: torch.from_numpy(np.ascontiguousarray(v.transpose(2, 0, 1)))
               for k, v in images.items()}
        rec = self.stores[s].recording(ref.recording)
        return {**out, "source": rec.source, "index": ref.index, "recording": rec.id}

    def __getitem__(self, item: int) -> dict:
        s, ref = self.scans[item % len(self.scans)]
        images = self.frame_images(s, ref, self.draw_fallback())
        return self.finish(self.place(images, images["mask"][..., 0]), s, ref)


class ColourFramePairs(ColourPairs):
    """Colour samples of scans t and t + 1 cut alike, with t's pixel correspondences in t + 1.

    A sample holds ColourPairs' keys for scan t and, suffixed ``_next``, for scan t + 1 (same
    window, flip, L augmentation draw and luminance channel), and ``match_xy`` (2, h, w) /
    ``match_valid`` (1, h, w) as :class:`lidarenh.data.frame_pairs.FramePairs` has them: for
    the downstream-aware objective on the colorized images (lidarenh.training.colorize).

    Args:
        poses: (store number, recording id) -> (N, 4, 4) world <- sensor poses per scan.
        scans: candidate first scans (:func:`lidarenh.data.frame_pairs.posed_pairs`).
        Others: see :class:`ColourPairs`.
    """

    def __init__(self, stores: Sequence[PreparedStore], scans: Sequence[tuple[int, ScanRef]],
                 poses: dict[tuple[int, str], np.ndarray], spec: str | ColourSpec = "lab",
                 **options) -> None:
        super().__init__(stores, posed_pairs(scans, poses), spec, **options)
        self.matches = PairMatches(self.stores, poses)

    def __getitem__(self, item: int) -> dict:
        s, ref = self.scans[item % len(self.scans)]
        fallback = self.draw_fallback()
        images = (self.frame_images(s, ref, fallback)
                  | self.frame_images(s, ScanRef(ref.recording, ref.index + 1), fallback, "_next"))
        window = self.draw_window(images["mask"][..., 0])
        images = {k: self.cut(v, window) for k, v in images.items()}
        xy, matched = self.matches(s, ref)
        match_xy, match_valid = window_matches(self.cut(xy, window), self.cut(matched, window),
                                               window, xy.shape[1])
        sample = self.finish(images, s, ref, ("", "_next"))
        return sample | {"match_xy": match_xy, "match_valid": match_valid}


class ColourDataModule(LidarImageDataModule):
    """Colorization batches from recordings, prepared stores and/or the simulator.

    Batches: ``luminance`` (B, 1, h, w), ``chroma`` (B, 2, h, w), ``mask`` (B, 1, h, w) bool
    (see :class:`ColourPairs`). Recordings need near-IR and reflectivity; frames without
    signal use the spec's fallback luminance (reflectivity by default).

    Args:
        spec: colour spec, ``"lab"`` or ``"rgb"`` (or a ColourSpec).
        crop: (h, w) training crops (full scans for validation).
        multiple: full validation scans are trimmed to this (row, column) multiple.
        min_crop_valid: valid fraction a training crop should reach (redrawn up to 10 times);
            the OS0 lab scans are ~75 % empty, so mostly-empty crops would dominate them.
        source_weights: training draws per scan of a named recording (see
            :class:`LidarImageDataModule`).
        simulations: more simulated sequences besides `simulate`, one mapping each (same keys:
            ``scene``, ``scans``, ``sensor``, ``seed``, ``out``), for variety of scenes,
            lighting and sensor models; each is simulated once and is one more recording
            (named e.g. ``forest-6scans-sensoros1-64``, usable in `holdout`).
        augment: training-time gain / gamma / noise / fallback-luminance changes of L, a
            :class:`LuminanceAugment` mapping (``true`` = its defaults); none by default.
        pairs: training samples are consecutive-frame pairs with pixel correspondences
            (:class:`ColourFramePairs`) for the downstream-aware objective; validation stays
            single scans. Only recordings with poses give pairs.
        pose_files: recording name -> trajectory file for its relative poses (e.g. its
            KISS-ICP estimate) when it has no ground truth of its own.
        Others: see :class:`LidarImageDataModule` (channel, scale, degradation are unused).
    """

    def __init__(
        self,
        sources: list[str | dict] | None = None,
        spec: str | ColourSpec = "lab",
        crop: tuple[int, int] | None = (64, 256),
        batch_size: int = 8,
        num_workers: int = 2,
        holdout: dict | list[str] | None = None,
        val_fraction: float = 0.1,
        store_dir: str | None = None,
        simulate: dict | None = None,
        flip: bool = True,
        crops_per_scan: int = 8,
        multiple: tuple[int, int] = (1, 1),
        min_crop_valid: float = 0.3,
        source_weights: dict[str, int] | None = None,
        simulations: list[dict] | None = None,
        augment: dict | bool | None = None,
        pairs: bool = False,
        pose_files: dict[str, str] | None = None,
    ) -> None:
        super().__init__(
            sources=sources, channel="range", scale=2, degradation="area", crop=crop,
            batch_size=batch_size, num_workers=num_workers, holdout=holdout,
            val_fraction=val_fraction, store_dir=store_dir, simulate=simulate, flip=flip,
            crops_per_scan=crops_per_scan, source_weights=source_weights, pairs=pairs,
            pose_files=pose_files,
        )
        self.spec = spec
        self.multiple = (int(multiple[0]), int(multiple[1]))
        self.min_crop_valid = min_crop_valid
        self.simulations = [dict(s) for s in simulations or []]
        self.augment = luminance_augment(augment)
        if store_dir is None and self.simulations:  # the cache key must see them too
            self.store_dir = default_store_dir(self.sources, [simulate, self.simulations])
        self._mean_chroma: torch.Tensor | None = None

    # the colorizer reads the paper's per-scan 8-bit image (99th percentile -> 255)
    STATISTICS_SCALE_INVARIANT = True

    def statistics_channels(self) -> list[str]:
        """The intensity channels L and the pseudo-colour target are made of."""
        return ["signal", "near_ir", "reflectivity"]

    def _recording_sources(self) -> list[str]:
        """Recordings, `simulate`'s sequence and every one of `simulations` (simulated once)."""
        return [*super()._recording_sources(), *(str(self._simulated(s)) for s in self.simulations)]

    def _has_recordings(self) -> bool:
        return bool(self.simulations) or super()._has_recordings()

    def make_dataset(self, split: str) -> ColourPairs:
        options = {**self.crop_options(split), "multiple": self.multiple,
                   "min_crop_valid": self.min_crop_valid,
                   "augment": self.augment if split == "train" else None}
        if self.pairs and split == "train":
            return ColourFramePairs(self.stores, self.scans(split), self.pair_poses(), self.spec,
                                    **options)
        return ColourPairs(self.stores, self.scans(split), self.spec, **options)

    @property
    def mean_chroma(self) -> torch.Tensor:
        """(2,) float32 mean chroma over the valid pixels of every training scan (after setup).

        Each scan counts once: `source_weights` changes how often a scan is drawn, not the
        baseline.
        """
        if self._mean_chroma is None:
            data = ColourPairs(self.stores, list(dict.fromkeys(self.scans("train"))), self.spec)
            total, count = torch.zeros(2, dtype=torch.float64), 0
            for s, ref in data.scans:
                pc = data.target(s, ref)
                total += pc.chroma[:, pc.valid].double().sum(dim=1)
                count += int(pc.valid.sum())
            self._mean_chroma = (total / max(count, 1)).float()
        return self._mean_chroma


__all__ = ["ColourDataModule", "ColourFramePairs", "ColourPairs", "LuminanceAugment"]
