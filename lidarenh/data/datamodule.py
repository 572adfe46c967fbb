"""`LidarImageDataModule`: recordings or prepared stores -> SR training and validation batches."""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from pathlib import Path

import lightning as L
import numpy as np
from lightning.pytorch.utilities.rank_zero import rank_zero_info
from torch.utils.data import DataLoader, Dataset

from lidarenh.data.datasets import SRPairs
from lidarenh.data.distributed import evaluation_sampler
from lidarenh.data.frame_pairs import FramePairs, recording_poses
from lidarenh.data.split import assign_split, parse_holdout, present_names, tail_holdout
from lidarenh.data.store import MANIFEST, PreparedStore, ScanRef, prepare_store
from lidarenh.data.value_stats import store_statistics
from lidarenh.errors import ConfigError
from lidarenh.io.frame import CHANNELS
from lidarenh.io.images import source_text
from lidarenh.preprocess.degrade import scale_factors
from lidarenh.preprocess.normalize import ChannelNorm


def simulation_name(simulate: dict) -> str:
    """The folder name of a simulated sequence (``scene``, ``scans`` and the other keys of
    `simulate`), e.g. ``hall-5scans-sensoros0-64``: the recording's name in `holdout`."""
    sim = dict(simulate)
    scene, scans = sim.pop("scene", "road"), int(sim.pop("scans", 20))
    suffix = ".bag" if sim.get("layout") == "tiers" else ""
    return "-".join([scene, f"{scans}scans", *(f"{k}{sim[k]}" for k in sorted(sim))]) + suffix


def default_store_dir(sources: list[str], simulate: dict | None) -> Path:
    """``$XDG_CACHE_HOME/lidarenh/stores/<hash of the inputs>`` (~/.cache when unset)."""
    key = json.dumps([sorted(str(Path(s).resolve()) for s in sources), simulate], sort_keys=True)
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "lidarenh" / "stores" / hashlib.sha1(key.encode()).hexdigest()[:12]


class LidarImageDataModule(L.LightningDataModule):
    """Self-supervised SR batches from recordings, prepared stores and/or the simulator.

    Each source is a prepared store (a folder with manifest.json) or a recording that
    :func:`lidarenh.io.sources.open_recording` reads; recordings (and the simulated sequence)
    are prepared once into ``store_dir/store`` and read memory-mapped by every worker.

    Batches (dicts, see :class:`lidarenh.data.datasets.SRPairs`): ``lr`` (B, 1, h, w),
    ``hr`` (B, 1, H, W), ``lr_mask``/``hr_mask`` bool, normalised units
    (:attr:`normalization`), ``source`` (list[str]), ``index`` (B,). Training uses random
    crops wrapping in azimuth; validation uses full scans (batched when they share a size).
    The split always follows `holdout` and `val_fraction` given here, also for store sources
    (whose manifest split is what `lidarenh prepare` was told).

    Args:
        sources: paths of recordings or prepared stores, or folders of lidar images with
            their channel and scale, ``{path: DIR, channel: signal, scale: 256}`` or
            ``DIR?channel=signal&scale=256`` (see :mod:`lidarenh.io.images`).
        channel: ``"range"``, ``"signal"``, ``"near_ir"`` or ``"reflectivity"``.
        scale: 2, 3 or 4.
        degradation: ``"area"``, ``"beams"`` or ``"both"`` (see lidarenh.preprocess.degrade).
        crop: (h, w) of training crops; None trains on full scans.
        batch_size: training batch size (validation too when full scans share a size).
        num_workers: DataLoader worker processes (persistent when > 0).
        holdout: validation scans/recordings, e.g. ``["os1-128-city-3scans.bag:2",
            "os0-128-lab-2scans:1"]`` or ``{"os1-128-city-3scans.bag": [2]}``. Names of
            recordings that are not among the sources are left out (one line says so), so a
            shipped config runs on the user's own recording; a scan that the named recording
            lacks is an error.
        val_fraction: tail fraction of every other recording used for validation. When the
            hold-out and `val_fraction` give no validation scan, the last
            ``min(2, usable // 2)`` scans of each recording are held out (one line names them,
            :func:`lidarenh.data.split.tail_holdout`); with a single usable scan in every
            recording, one line says there is no validation and how to give some.
        store_dir: working folder: ``store/`` (prepared store) and ``sim/`` (simulated
            sequences); default a cache folder named by a hash of the inputs.
        simulate: keyword arguments of :func:`lidarenh.sim.simulate_sequence` (``scene``,
            ``scans``, ``sensor``, ``seed``, ...): that sequence is simulated into
            ``store_dir/sim`` when absent and used as one more source.
        flip: random horizontal flips in training.
        crops_per_scan: random crops per training scan per epoch.
        skip_missing_channel: leave out (with a warning) recordings that lack `channel`,
            e.g. the signal-less city bag when training a signal model on several sources;
            by default such a recording is an error naming the file and the channel.
        val_batch_size: full scans per validation batch (default `batch_size`); always 1
            when validation recordings differ in size.
        source_weights: recording name (as in `holdout`) -> how many times each of its
            training scans is drawn per epoch relative to the others (default 1), e.g.
            ``{"os0-128-lab-2scans": 4}`` so that one real scan is not outweighed by many
            simulated ones. Validation scans are never repeated. Names of recordings that are
            not among the sources are left out, as in `holdout`.
        pairs: training samples are consecutive-frame pairs with pixel correspondences
            (:class:`lidarenh.data.frame_pairs.FramePairs`) for the downstream-aware objective
            (SRModule's ``repeatability_weight`` / ``descriptor_weight``); validation stays
            single scans. Only recordings with poses give pairs (one line names the others).
        pose_files: recording name -> trajectory file used for its relative poses instead of
            its own ground truth, e.g. KISS-ICP's estimate where it has none.
        gain_augment: training samples (single scans, not pairs) multiplied by a random gain
            log-uniform in [1 / gain_augment, gain_augment], LR and HR alike in sensor units
            (:class:`~lidarenh.data.datasets.SRPairs`' ``gain``); 1 (default): none.
    """

    def __init__(
        self,
        sources: list[str | dict] | None = None,
        channel: str = "range",
        scale: int = 2,
        degradation: str = "area",
        crop: tuple[int, int] | None = (64, 256),
        batch_size: int = 8,
        num_workers: int = 2,
        holdout: dict | list[str] | None = None,
        val_fraction: float = 0.1,
        store_dir: str | None = None,
        simulate: dict | None = None,
        flip: bool = True,
        crops_per_scan: int = 8,
        skip_missing_channel: bool = False,
        val_batch_size: int | None = None,
        source_weights: dict[str, int] | None = None,
        pairs: bool = False,
        pose_files: dict[str, str] | None = None,
        gain_augment: float = 1.0,
    ) -> None:
        super().__init__()
        self.save_hyperparameters()
        if not gain_augment >= 1 or (pairs and gain_augment != 1):
            raise ConfigError(f"data.gain_augment must be >= 1 and applies to single-scan "
                              f"samples only (pairs: false), found {gain_augment}")
        self.gain_augment = float(gain_augment)
        if channel not in CHANNELS:
            raise ConfigError(f"channel {channel!r} is not one of {', '.join(CHANNELS)}")
        self.factors = scale_factors(degradation, scale)  # validates scale and degradation
        if not sources and not simulate:
            raise ConfigError("data: expected sources or a simulate section, found neither")
        self.sources = [source_text(s) for s in sources or []]
        self.channel = channel
        self.scale = scale
        self.degradation = degradation
        self.crop = None if crop is None else (int(crop[0]), int(crop[1]))
        self.batch_size = batch_size
        self.num_workers = num_workers
        self.holdout = parse_holdout(holdout)
        self.val_fraction = val_fraction
        self.simulate = dict(simulate) if simulate else None
        self.store_dir = Path(store_dir) if store_dir else default_store_dir(self.sources, simulate)
        self.flip = flip
        self.crops_per_scan = crops_per_scan
        self.skip_missing_channel = skip_missing_channel
        self.val_batch_size = val_batch_size
        self.source_weights = {str(k): int(v) for k, v in (source_weights or {}).items()}
        for name, weight in self.source_weights.items():
            if weight < 1:
                raise ConfigError(
                    f"source_weights {name!r}: expected a whole number >= 1, found {weight}"
                )
        self.pairs = bool(pairs)
        self.pose_files = {str(k): str(v) for k, v in (pose_files or {}).items()}
        self.stores: list[PreparedStore] = []
        self._splits: dict[str, list[tuple[int, ScanRef]]] = {}

    # --- what the model needs to know --------------------------------------------------------
    @property
    def normalization(self) -> dict:
        """The channel's normalisation constants, ``ChannelNorm.to_dict()`` (for checkpoints)."""
        return ChannelNorm.for_channel(self.channel).to_dict()

    @property
    def scale_factors(self) -> tuple[int, int]:
        """(row, column) factor from LR to HR: (k, k), or (k, 1) for ``beams``."""
        return self.factors

    # --- data preparation -------------------------------------------------------------------
    def _recording_sources(self) -> list[str]:
        """Sources that are recordings (not stores), with the simulated one, simulating it."""
        recordings = [s for s in self.sources if not (Path(s) / MANIFEST).is_file()]
        if self.simulate:
            recordings.append(str(self._simulated()))
        return recordings

    def _has_recordings(self) -> bool:
        return bool(self.simulate) or any(not (Path(s) / MANIFEST).is_file() for s in self.sources)

    def _simulated(self, simulate: dict | None = None) -> Path:
        """Path of the simulated sequence (`simulate`, default the ``simulate`` argument),
        simulating it first when it is not there.

        simulate_sequence writes to a staging sibling and renames at the end, so a killed run
        never leaves a half-written sequence that would pass for complete here.
        """
        sim = dict(simulate or self.simulate or {})
        name = simulation_name(sim)
        scene, scans = sim.pop("scene", "road"), int(sim.pop("scans", 20))
        out = Path(sim.pop("out", self.store_dir / "sim" / name))
        if out.exists():
            return out
        from rich.console import Console
        from rich.progress import Progress

        # deferred: data runs the simulator only for a config with a simulate section
        from lidarenh.sim import simulate_sequence

        out.parent.mkdir(parents=True, exist_ok=True)
        console = Console(stderr=True)
        with Progress(console=console, transient=True, disable=not console.is_terminal) as bar:
            task = bar.add_task(f"simulating {out.name}", total=scans)
            simulate_sequence(
                scene, scans, out=out, progress=lambda done, _: bar.update(task, completed=done),
                **sim,
            )
        return out

    def prepare_data(self) -> None:
        """Simulate (if asked) and prepare the recording sources; a no-op once done."""
        recordings = self._recording_sources()
        if recordings:
            prepare_store(
                recordings, self.store_dir / "store", holdout=None, val_fraction=0.0
            )

    def setup(self, stage: str | None = None) -> None:
        """Open the stores and split their scans into train and validation."""
        if self.stores:
            return
        paths = [Path(s) for s in self.sources if (Path(s) / MANIFEST).is_file()]
        if self._has_recordings():
            if not (self.store_dir / "store" / MANIFEST).is_file():
                self.prepare_data()
            paths.append(self.store_dir / "store")
        self.stores = [PreparedStore(p) for p in paths]
        recs = [(s, r) for s, store in enumerate(self.stores) for r in store.recordings]
        names = [r.names for _, r in recs]
        holdout, left_out = present_names(self.holdout, names)
        weights, unweighted = present_names(self.source_weights, names, "source_weights")
        labels = assign_split([(r.names, r.shape[0]) for _, r in recs], holdout, self.val_fraction)
        used = []
        for (s, rec), rec_labels in zip(recs, labels, strict=True):
            lacking = [c for c in self.required_channels() if c not in rec.channels]
            if lacking and self.skip_missing_channel:
                warnings.warn(
                    f"{rec.source}: left out, it lacks {', '.join(lacking)}", stacklevel=2
                )
                continue
            used.append((s, rec, rec_labels))
        picked = tail_holdout([(rec.names, rec_labels, rec.empty) for _, rec, rec_labels in used])
        for line in (left_out, unweighted, picked):
            if line:
                rank_zero_info(line)
        self._splits = {"train": [], "val": []}
        for s, rec, rec_labels in used:
            weight = max([weights[n] for n in rec.names if n in weights], default=1)
            for i, label in enumerate(rec_labels):
                if i not in rec.empty:
                    copies = weight if label == "train" else 1
                    self._splits[label].extend([(s, ScanRef(rec.id, i))] * copies)

    def required_channels(self) -> list[str]:
        """Channels every recording must have for :meth:`make_dataset`'s samples."""
        return [self.channel]

    def statistics_channels(self) -> list[str]:
        """Channels whose training values a checkpoint records (the one the model reads)."""
        return [self.channel]

    # False: the model reads the channel in fixed (normalised) sensor units, so its training
    # range is a range of sensor values; True: it rescales every image itself first
    STATISTICS_SCALE_INVARIANT = False

    def training_statistics(self) -> dict:
        """The value statistics of the training split (lidarenh.data.value_stats), measured
        once after :meth:`setup`; a checkpoint records them so a recording in other units is
        named before a model runs on it."""
        if getattr(self, "_training_statistics", None) is None:
            self._training_statistics = store_statistics(
                self.stores, self.scans("train"), self.statistics_channels(),
                None if self.STATISTICS_SCALE_INVARIANT else self.normalization,
                self.STATISTICS_SCALE_INVARIANT)
        return self._training_statistics

    def scans(self, split: str) -> list[tuple[int, ScanRef]]:
        """(store number, scan) pairs of ``"train"`` or ``"val"`` (after :meth:`setup`)."""
        return list(self._splits.get(split, []))

    # --- datasets and loaders ---------------------------------------------------------------
    def make_dataset(self, split: str) -> Dataset:
        """The dataset of one split; COLOR's module overrides this for colour pairs."""
        if self.pairs and split == "train":
            return FramePairs(self.stores, self.scans(split), self.pair_poses(), self.channel,
                              self.scale, self.degradation, **self.crop_options(split))
        return SRPairs(
            self.stores,
            self.scans(split),
            self.channel,
            self.scale,
            self.degradation,
            **self.crop_options(split),
            gain=self.gain_augment if split == "train" else 1.0,
        )

    def pair_poses(self) -> dict[tuple[int, str], np.ndarray]:
        """(store number, recording id) -> (N, 4, 4) poses of every training recording that
        has them (:func:`~lidarenh.data.frame_pairs.recording_poses`); one line per recording
        says where its poses come from, or that it gives no pairs."""
        if getattr(self, "_pair_poses", None) is None:
            self._pair_poses = {}
            for s, rec_id in dict.fromkeys((s, ref.recording) for s, ref in self.scans("train")):
                rec = self.stores[s].recording(rec_id)
                file = next((self.pose_files[n] for n in rec.names if n in self.pose_files), None)
                found = recording_poses(rec, file)
                if found is None:
                    rank_zero_info(f"{rec.source}: no ground truth and no pose file, no pairs")
                    continue
                self._pair_poses[(s, rec_id)], where = found
                rank_zero_info(f"{Path(rec.source).name}: frame pairs posed by {where}")
        return self._pair_poses

    def crop_options(self, split: str) -> dict:
        """``crop``, ``flip`` and ``repeats`` of a split's ScanCrops: random (flipped) crops,
        `crops_per_scan` per scan, in training; every full scan once, unflipped, otherwise."""
        train = split == "train"
        return {
            "crop": self.crop if train else None,
            "flip": self.flip and train,
            "repeats": self.crops_per_scan if train else 1,
        }

    def _loader(self, dataset: Dataset, batch_size: int, shuffle: bool) -> DataLoader:
        return DataLoader(
            dataset,
            batch_size=batch_size,
            shuffle=shuffle,
            # validation / test under DDP: each scan once (no padding repeats), see distributed.py
            sampler=None if shuffle else evaluation_sampler(dataset),
            drop_last=shuffle and len(dataset) >= batch_size,
            num_workers=self.num_workers,
            persistent_workers=self.num_workers > 0,
        )

    def train_dataloader(self) -> DataLoader:
        dataset = self.make_dataset("train")
        return self._loader(dataset, self.batch_size, shuffle=True)

    def val_dataloader(self) -> DataLoader | list:
        if not self.scans("val"):
            return []
        dataset = self.make_dataset("val")
        # Full scans batch only when every validation recording has the same size.
        shapes = {self.stores[s].recording(ref.recording).shape[1:] for s, ref in self.scans("val")}
        batch = (self.val_batch_size or self.batch_size) if len(shapes) == 1 else 1
        return self._loader(dataset, batch, shuffle=False)
