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

import numpy as np
import torch

from lidarenh.data.datamodule import LidarImageDataModule
from lidarenh.data.datasets import ScanCrops
from lidarenh.data.store import PreparedStore, ScanRef
from lidarenh.errors import LidarEnhError
from lidarenh.preprocess.colour import CHANNEL_NAMES, ColourSpec, PseudoColour, pseudo_colour

CACHE_SCANS = 512  # targets kept per worker (~1.5 MB each at 128 x 1024)


class ColourPairs(ScanCrops):
    """Pseudo-colour samples of prepared scans, cropped (wrapping in azimuth) and flipped.

    Each sample is a dict:
        ``luminance`` (1, h, w) float32 in [0, 1]: the network input;
        ``chroma`` (2, h, w) float32: Lab (a, b) / 128 target, 0 where invalid;
        ``mask`` (1, h, w) bool: True where the scan has a return;
        ``source`` (str), ``index`` (int), ``recording`` (str): where the scan came from.

    Args:
        spec: colour spec name or :class:`ColourSpec` (see lidarenh.preprocess.colour).
        multiple: full scans are trimmed to this (row, column) multiple.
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
    ) -> None:
        super().__init__(stores, scans, crop=crop, flip=flip, repeats=repeats,
                         multiple=multiple, min_crop_valid=min_crop_valid)
        self.spec = spec
        self._cache: dict[tuple[int, ScanRef], PseudoColour] = {}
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

    def __getitem__(self, item: int) -> dict:
        s, ref = self.scans[item % len(self.scans)]
        pc = self.target(s, ref)
        images = {
            "luminance": pc.luminance.numpy().transpose(1, 2, 0),  # (H, W, 1)
            "chroma": pc.chroma.numpy().transpose(1, 2, 0),  # (H, W, 2)
            "mask": pc.valid.numpy()[..., None],  # (H, W, 1)
        }
        images = self.place(images, images["mask"][..., 0])
        out = {k: torch.from_numpy(np.ascontiguousarray(v.transpose(2, 0, 1)))
               for k, v in images.items()}
        rec = self.stores[s].recording(ref.recording)
        return {**out, "source": rec.source, "index": ref.index, "recording": rec.id}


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
    ) -> None:
        super().__init__(
            sources=sources, channel="range", scale=2, degradation="area", crop=crop,
            batch_size=batch_size, num_workers=num_workers, holdout=holdout,
            val_fraction=val_fraction, store_dir=store_dir, simulate=simulate, flip=flip,
            crops_per_scan=crops_per_scan, source_weights=source_weights,
        )
        self.spec = spec
        self.multiple = (int(multiple[0]), int(multiple[1]))
        self.min_crop_valid = min_crop_valid
        self._mean_chroma: torch.Tensor | None = None

    def make_dataset(self, split: str) -> ColourPairs:
        return ColourPairs(
            self.stores,
            self.scans(split),
            self.spec,
            **self.crop_options(split),
            multiple=self.multiple,
            min_crop_valid=self.min_crop_valid,
        )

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


__all__ = ["ColourDataModule", "ColourPairs"]
