"""Self-supervised SR pairs from a prepared store: HR = a real image, LR = degrade(HR)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch.utils.data import Dataset

from lidarenh.data.crop import crop_wrapped, random_crop_origin
from lidarenh.data.store import PreparedStore, ScanRef
from lidarenh.errors import ConfigError, LidarEnhError
from lidarenh.preprocess.degrade import degrade, scale_factors
from lidarenh.preprocess.normalize import ChannelNorm

# A random crop is drawn again (up to this many times) while it has fewer valid pixels than
# `min_crop_valid`: the OS0 lab recording is ~75 % empty, and all-invalid crops teach nothing.
CROP_TRIES = 10


def check_channel(
    stores: Sequence[PreparedStore], scans: Sequence[tuple[int, ScanRef]], channel: str
) -> None:
    """Raise LidarEnhError naming the recording file when one of `scans` lacks `channel`."""
    for s, rec_id in {(s, ref.recording) for s, ref in scans}:
        rec = stores[s].recording(rec_id)
        if channel not in rec.channels:
            raise LidarEnhError(
                f"{rec.source}: channel {channel!r} is absent from this recording "
                f"(it has {', '.join(rec.channels)})"
            )


class ScanCrops(Dataset):
    """Base of the pair datasets: picks a scan, crops (wrapping in azimuth) and flips.

    Subclasses (SR pairs here, colour pairs in COLOR's module) turn the cropped channel
    images into the sample dict in :meth:`make_sample`.

    Args:
        stores: the stores the scans come from.
        scans: (store number, scan) pairs.
        crop: (h, w) HR crop, or None for full scans (trimmed to a multiple of `multiple`).
        flip: mirror horizontally (reverse azimuth) with probability 0.5.
        repeats: each scan appears this many times per epoch (a new random crop each time).
        multiple: (row, column) multiple HR sizes must have (the degradation's factors).
        min_crop_valid: fraction of valid pixels a random crop should reach (see CROP_TRIES).
    """

    def __init__(
        self,
        stores: Sequence[PreparedStore],
        scans: Sequence[tuple[int, ScanRef]],
        *,
        crop: tuple[int, int] | None = None,
        flip: bool = False,
        repeats: int = 1,
        multiple: tuple[int, int] = (1, 1),
        min_crop_valid: float = 0.05,
    ) -> None:
        if not scans:
            raise ConfigError("dataset has no scans (every scan is held out or the store is empty)")
        self.stores = list(stores)
        self.scans = list(scans)
        self.crop = None if crop is None else (int(crop[0]), int(crop[1]))
        self.flip = flip
        self.repeats = max(1, int(repeats))
        self.multiple = multiple
        self.min_crop_valid = min_crop_valid
        if self.crop is not None:
            if self.crop[0] % multiple[0] or self.crop[1] % multiple[1]:
                raise ConfigError(
                    f"crop {self.crop[0]} x {self.crop[1]} must be a multiple of {multiple[0]} "
                    f"x {multiple[1]} (the degradation's scale)"
                )
            for s, rec_id in {(s, ref.recording) for s, ref in self.scans}:
                rec = self.stores[s].recording(rec_id)
                _, h, w = rec.shape
                if self.crop[0] > h or self.crop[1] > w:
                    raise ConfigError(
                        f"{rec.source}: crop {self.crop[0]} x {self.crop[1]} is larger than its "
                        f"{h} x {w} scans; choose a smaller crop"
                    )

    def __len__(self) -> int:
        return len(self.scans) * self.repeats

    def window(self, item: int, channels: Sequence[str], valid_of: str) -> dict:
        """Crop the `channels` of scan `item` at one random place (or take the full scan).

        Returns:
            ``{channel: (h, w) float32, f"{channel}_valid": (h, w) bool, "ref": ScanRef,
            "store": int}``; the crop is placed so `valid_of`'s mask is not nearly empty.
        """
        s, ref = self.scans[item % len(self.scans)]
        store = self.stores[s]
        images = {c: store.image(ref, c) for c in channels}
        images.update({f"{c}_valid": store.valid(ref, c) for c in channels})
        out = self.place(images, images[f"{valid_of}_valid"])
        out = {k: np.array(v) for k, v in out.items()}  # own, writable copies, not map views
        return {**out, "ref": ref, "store": s}

    def place(self, images: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
        """Trim, or randomly crop, and maybe flip (H, W, ...) `images` of one scan alike.

        Full scans (no `crop`) are trimmed to the (row, column) `multiple`; a crop is drawn
        again (up to CROP_TRIES times) while its share of True in (H, W) `mask` is below
        `min_crop_valid`. Returns views or copies, not necessarily contiguous.
        """
        window = self.draw_window(mask)
        return {k: self.cut(v, window) for k, v in images.items()}

    def draw_window(self, mask: np.ndarray) -> tuple[int, int, bool]:
        """(row0, col0, flip) of one sample's window (see :meth:`place`); full scans start at
        the origin."""
        row0 = col0 = 0
        if self.crop is not None:
            for _ in range(CROP_TRIES):
                row0, col0 = random_crop_origin(mask.shape, self.crop)
                if crop_wrapped(mask, row0, col0, self.crop).mean() >= self.min_crop_valid:
                    break
        return row0, col0, self.flip and bool(torch.rand(()) < 0.5)

    def cut(self, image: np.ndarray, window: tuple[int, int, bool]) -> np.ndarray:
        """(H, W, ...) -> its part in `window` (:meth:`draw_window`): a crop, or the full scan
        trimmed to `multiple`; flipped in azimuth when the window says so."""
        row0, col0, flip = window
        if self.crop is None:
            my, mx = self.multiple
            h, w = image.shape[:2]
            image = image[: h - h % my, : w - w % mx]
        else:
            image = crop_wrapped(image, row0, col0, self.crop)
        return image[:, ::-1] if flip else image


class SRPairs(ScanCrops):
    """(LR, HR) pairs of one channel, in normalised units, with validity masks.

    Each sample is a dict:
        ``hr`` (1, H, W) float32 and ``hr_mask`` (1, H, W) bool: the real image (crop);
        ``lr`` (1, H/ky, W/kx) float32 and ``lr_mask`` bool: degrade(HR), degraded in sensor
        units (photons and metres average linearly) and then normalised;
        ``source`` (str, recording path), ``index`` (int, scan number in that recording),
        ``recording`` (str, id in the store).
    Invalid pixels are 0 in ``lr``/``hr``; only the masks say which they are.

    Args:
        channel: ``"range"``, ``"signal"``, ``"near_ir"`` or ``"reflectivity"``.
        scale, degradation: see :func:`lidarenh.preprocess.degrade`.
        norm: the channel's normalisation (default: its documented constants).
        gain: augmentation by a random gain: each sample's LR and HR images are multiplied
            alike, in sensor units before normalisation, by one gain drawn log-uniformly in
            [1 / gain, gain] (1: none), so a model that reads fixed units meets other ones.
        Others: see :class:`ScanCrops`.
    """

    def __init__(
        self,
        stores: Sequence[PreparedStore],
        scans: Sequence[tuple[int, ScanRef]],
        channel: str = "range",
        scale: int = 2,
        degradation: str = "area",
        *,
        crop: tuple[int, int] | None = None,
        flip: bool = False,
        repeats: int = 1,
        norm: ChannelNorm | None = None,
        min_crop_valid: float = 0.05,
        gain: float = 1.0,
    ) -> None:
        if not gain >= 1:
            raise ConfigError(f"the gain augmentation must be >= 1 (1: none), found {gain}")
        factors = scale_factors(degradation, scale)
        super().__init__(
            stores, scans, crop=crop, flip=flip, repeats=repeats, multiple=factors,
            min_crop_valid=min_crop_valid,
        )
        check_channel(self.stores, self.scans, channel)
        self.channel = channel
        self.scale = scale
        self.degradation = degradation
        self.norm = norm or ChannelNorm.for_channel(channel)
        self.gain = float(gain)

    def __getitem__(self, item: int) -> dict:
        w = self.window(item, [self.channel], self.channel)
        hr = torch.from_numpy(w[self.channel])[None]  # (1, H, W) sensor units
        hr_mask = torch.from_numpy(w[f"{self.channel}_valid"])[None]
        lr, lr_mask = degrade(hr, hr_mask, self.scale, self.degradation)
        if self.gain > 1:  # log-uniform in [1 / gain, gain], the same for LR and HR
            g = self.gain ** (2 * float(torch.rand(())) - 1)
            lr, hr = lr * g, hr * g
        rec = self.stores[w["store"]].recording(w["ref"].recording)
        return {
            "lr": self.norm(lr, lr_mask),
            "hr": self.norm(hr, hr_mask),
            "lr_mask": lr_mask,
            "hr_mask": hr_mask,
            "source": rec.source,
            "index": w["ref"].index,
            "recording": rec.id,
        }


__all__ = ["SRPairs", "ScanCrops", "check_channel"]
