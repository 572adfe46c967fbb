"""Folders of lidar images (8/16-bit PNG or .npy) as training and SR-scoring sources.

A folder of images has no geometry and no points: it can fill a prepared store for SR and
colorization training (``data.sources``) and be scored by eval/sr_quality.py, but it is not a
recording: :func:`lidarenh.io.sources.open_recording`, and so the odometry score, refuses it
with one sentence (:func:`not_a_recording`).

The channel each folder holds and its scale (sensor units per stored unit) are part of the
source entry, because an image file cannot say them: the TIERS signal PNGs are the 16-bit
signal divided by 256, so ``scale: 256`` gives photon counts back. Entries, as a string
(command line, ``data.sources``) or a mapping (YAML)::

    DIR?channel=signal&scale=256                    {path: DIR, channel: signal, scale: 256}
    DIR?channels=signal:1,near_ir:1,reflectivity:1  {path: DIR, channels: {signal: 1, ...}}

The first reads the images in DIR itself; the second one subfolder per channel (named as the
channel, or ``signal_image``, ``nearir_image``, ``reflec_image``, ``range_image``), holding the
same file names. Files are taken in natural order (image_2.png before image_10.png); all must
have one size. A pixel is valid where its stored value is > 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lidarenh.errors import ConfigError, LidarEnhError, fail
from lidarenh.io.frame import CHANNELS
from lidarenh.io.paths import natural_sorted, split_query

IMAGE_SUFFIXES = (".png", ".npy")
IMAGE_OPTIONS = ("channel", "scale", "channels")
# Subfolder names of a multi-channel folder, per channel (the driver's image topic names too).
CHANNEL_FOLDERS = {
    "range": ("range", "range_image"),
    "signal": ("signal", "signal_image", "intensity"),
    "near_ir": ("near_ir", "nearir", "nearir_image", "ambient"),
    "reflectivity": ("reflectivity", "reflec", "reflec_image"),
}
EXAMPLE = "DIR?channel=signal&scale=256 (or {path: DIR, channel: signal, scale: 256})"


def not_a_recording(path: Path) -> LidarEnhError:
    """The one sentence for a folder of images used where scans with points are needed."""
    return fail(path, "a recording with points",
                "a folder of lidar images (images train and score SR and colorization, declared "
                "as DIR?channel=signal&scale=256 in data.sources or eval/sr_quality.py, but "
                "have no points to sample for odometry)")


def is_image_folder(path: Path) -> bool:
    """True for a folder holding PNG / .npy images (directly or in channel subfolders)."""
    if not path.is_dir():
        return False
    folders = [path] + [path / n for names in CHANNEL_FOLDERS.values() for n in names]
    return any(f.is_dir() and _image_files(f) for f in folders)


def _image_files(folder: Path) -> list[Path]:
    return natural_sorted(p for p in folder.iterdir()
                          if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)


@dataclass(frozen=True)
class ImageSource:
    """A parsed image-folder entry: the folder and channel -> scale (sensor units per stored
    unit); `single` when the images lie in the folder itself (one channel)."""

    path: Path
    scales: tuple[tuple[str, float], ...]
    single: bool

    @property
    def text(self) -> str:
        """The entry as one string, :func:`parse_image_source` reads it back."""
        if self.single:
            (channel, scale), = self.scales
            return f"{self.path}?channel={channel}&scale={scale:.12g}"
        return f"{self.path}?channels=" + ",".join(f"{c}:{s:.12g}" for c, s in self.scales)


def parse_image_source(entry: str | Path | dict) -> ImageSource | None:
    """The ImageSource of an entry that declares image channels; None for anything else.

    Raises:
        ConfigError: a declared channel that is unknown, a missing or non-positive scale, or
            channel and channels both given.
    """
    if isinstance(entry, dict):
        entry = dict(entry)
        if "path" not in entry:
            raise ConfigError(f"data source {entry}: expected a 'path' key, e.g. {EXAMPLE}")
        path, options = Path(str(entry.pop("path"))), entry
    else:
        path, options = split_query(entry)
    if not set(options) & set(IMAGE_OPTIONS):
        return None
    unknown = sorted(set(options) - set(IMAGE_OPTIONS))
    if unknown:
        raise ConfigError(f"{path}: image source option {unknown[0]!r} is unknown "
                          f"(it takes {', '.join(IMAGE_OPTIONS)})")
    if "channels" in options:
        if "channel" in options or "scale" in options:
            raise ConfigError(f"{path}: give channel and scale, or channels, not both")
        scales = _channel_scales(path, options["channels"])
        return ImageSource(path, tuple(scales.items()), single=False)
    if "channel" not in options or "scale" not in options:
        raise ConfigError(f"{path}: an image source declares its channel and scale, e.g. "
                          f"{EXAMPLE}; found only {', '.join(options)}")
    scales = _channel_scales(path, {options["channel"]: options["scale"]})
    return ImageSource(path, tuple(scales.items()), single=True)


def source_text(entry: str | Path | dict) -> str:
    """A ``data.sources`` entry as one string: image sources (string or mapping) in the form
    :func:`parse_image_source` reads back, anything else as given."""
    image = parse_image_source(entry)
    if image is not None:
        return image.text
    if isinstance(entry, dict):
        raise ConfigError(f"data source {entry}: a mapping is an image source and declares "
                          f"its channel and scale, e.g. {EXAMPLE}")
    return str(entry)


def _channel_scales(path: Path, spec: str | dict) -> dict[str, float]:
    """channel -> scale from ``"signal:256,near_ir:1"`` or a mapping, in canonical order."""
    if isinstance(spec, str):
        pairs = [item.partition(":") for item in spec.split(",") if item.strip()]
        if any(not sep for _, sep, _ in pairs):
            raise ConfigError(f"{path}: expected channels=CHANNEL:SCALE,..., found {spec!r}")
        spec = {c.strip(): s for c, _, s in pairs}
    scales = {}
    for channel, scale in spec.items():
        if channel not in CHANNELS:
            raise ConfigError(f"{path}: image channel {channel!r} is not one of "
                              f"{', '.join(CHANNELS)}")
        try:
            value = float(scale)
        except (TypeError, ValueError):
            value = float("nan")
        if not value > 0:
            raise ConfigError(f"{path}: the scale of {channel} must be a positive number "
                              f"(sensor units per stored unit), found {scale!r}")
        scales[channel] = value
    return {c: scales[c] for c in CHANNELS if c in scales}


class ImageFolder:
    """The images of one :class:`ImageSource`, checked at opening (one size, same names).

    Attributes:
        path: the folder; channels: stored channels, canonical order; files: channel ->
            naturally sorted files; shape: (H, W) of every image.
    """

    def __init__(self, source: ImageSource | str | Path | dict):
        parsed = source if isinstance(source, ImageSource) else parse_image_source(source)
        if parsed is None:
            raise ConfigError(f"{source}: expected an image source with its channel and "
                              f"scale, e.g. {EXAMPLE}")
        self.source = parsed
        self.path = parsed.path
        if not self.path.is_dir():
            raise fail(self.path, "a folder of lidar images (.png, .npy)", "no such folder")
        self.scales = dict(parsed.scales)
        self.channels = list(self.scales)
        self.files = {c: self._channel_files(c) for c in self.channels}
        self._check_names()
        self.shape = self._common_shape()

    def __len__(self) -> int:
        return len(self.files[self.channels[0]])

    def _channel_files(self, channel: str) -> list[Path]:
        if self.source.single:
            folders = [self.path]
        else:
            folders = [self.path / n for n in CHANNEL_FOLDERS[channel] if (self.path / n).is_dir()]
            if not folders:
                raise fail(self.path, f"a subfolder for {channel} "
                           f"({' or '.join(CHANNEL_FOLDERS[channel])})", "none")
        files = _image_files(folders[0])
        if not files:
            raise fail(folders[0], "lidar images (.png, .npy)", "none")
        return files

    def _check_names(self) -> None:
        first = [p.stem for p in self.files[self.channels[0]]]
        for channel in self.channels[1:]:
            names = [p.stem for p in self.files[channel]]
            if names != first:
                extra = sorted(set(names) ^ set(first))[:3] or ["another order"]
                raise fail(self.files[channel][0].parent,
                           f"the same {len(first)} image names as the {self.channels[0]} folder",
                           f"{len(names)} images, differing in {', '.join(extra)}")

    def _common_shape(self) -> tuple[int, int]:
        shapes = {p: image_size(p) for files in self.files.values() for p in files}
        first = next(iter(shapes.values()))
        for p, shape in shapes.items():
            if shape != first:
                raise fail(p, f"a {first[0]} x {first[1]} image like "
                           f"{next(iter(shapes)).name} (every image of a folder alike)",
                           f"{shape[0]} x {shape[1]}")
        return first

    def image(self, index: int, channel: str) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) float32 `channel` of image `index` in sensor units, and (H, W) bool valid
        (stored value > 0)."""
        if channel not in self.scales:
            raise LidarEnhError(f"{self.path}: channel {channel!r} is absent from this image "
                                f"source (it has {', '.join(self.channels)})")
        if not -len(self) <= index < len(self):
            raise IndexError(f"image {index} of a folder with {len(self)} images")
        raw = read_image(self.files[channel][index])
        return (raw * np.float32(self.scales[channel])).astype(np.float32), raw > 0

    def scan(self, index: int) -> ImageScan:
        """Every channel of image `index` (see :meth:`image`)."""
        return ImageScan(str(self.path), index, {c: self.image(index, c) for c in self.channels})


@dataclass(frozen=True)
class ImageScan:
    """One image of a folder where SR scoring takes a scan: per channel the (H, W) float32
    image in sensor units and its (H, W) bool validity; no geometry, so no point clouds."""

    source: str
    index: int
    channels: dict[str, tuple[np.ndarray, np.ndarray]]
    geometry: None = None

    def image(self, channel: str) -> tuple[np.ndarray, np.ndarray]:
        """(image, valid) of `channel`; raises naming the folder when it lacks it."""
        if channel not in self.channels:
            raise LidarEnhError(f"{self.source}: channel {channel!r} is absent from this image "
                                f"source (it has {', '.join(self.channels)})")
        return self.channels[channel]


def image_size(path: Path) -> tuple[int, int]:
    """(H, W) of a PNG (from its header) or a 2-D .npy, without reading the pixels."""
    if path.suffix.lower() == ".npy":
        try:
            shape = np.load(path, mmap_mode="r").shape
        except (OSError, ValueError) as exc:
            raise fail(path, "a readable .npy image", str(exc)[:60]) from None
        if len(shape) != 2:
            raise fail(path, "a 2-D (H, W) image", f"shape {shape}")
        return int(shape[0]), int(shape[1])
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            mode, (w, h) = im.mode, im.size
    except (OSError, UnidentifiedImageError, SyntaxError, ValueError):  # SyntaxError: a bad chunk
        raise fail(path, "a readable PNG image", "unreadable content") from None
    if mode not in ("L", "I;16", "I;16B", "I"):
        raise fail(path, "a single-channel 8- or 16-bit PNG", f"mode {mode}")
    return h, w


def read_image(path: Path) -> np.ndarray:
    """(H, W) float32 stored values of an 8/16-bit grey PNG or a 2-D numeric .npy."""
    if path.suffix.lower() == ".npy":
        try:
            array = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError) as exc:
            raise fail(path, "a readable .npy image", " ".join(str(exc).split())[:80]) from None
        if array.ndim != 2 or array.dtype.kind not in "fiub":
            raise fail(path, "a 2-D numeric (H, W) image", f"{array.dtype} {array.shape}")
        return array.astype(np.float32)
    import zlib

    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            return np.asarray(im).astype(np.float32)
    except (OSError, UnidentifiedImageError, SyntaxError, ValueError, zlib.error) as exc:
        # PIL: "image file is truncated", a broken zlib stream, SyntaxError for a broken chunk
        raise fail(path, "a readable PNG image", " ".join(str(exc).split())[:80]) from None
