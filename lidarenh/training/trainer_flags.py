"""Trainer flags that switch off what a configured callback needs: drop that callback.

The trainer defaults (configs/trainer/default.yaml) list a RichProgressBar and a
LearningRateMonitor. Lightning refuses both when their prerequisite is switched off on the
command line: ``--trainer.enable_progress_bar=false`` with a progress-bar callback is a
MisconfigurationException at Trainer construction, ``--trainer.logger false`` makes
LearningRateMonitor (and DeviceStatsMonitor) raise when training starts. Both flags are
ordinary things to type, so :class:`TrainerFlagsCLI` leaves those callbacks out of the
config before anything is instantiated, and says so once.
"""

from __future__ import annotations

import importlib

from lightning.pytorch.callbacks import DeviceStatsMonitor, LearningRateMonitor
from lightning.pytorch.callbacks.progress import ProgressBar
from lightning.pytorch.cli import LightningCLI
from lightning.pytorch.utilities.rank_zero import rank_zero_info

NEED_A_LOGGER = (LearningRateMonitor, DeviceStatsMonitor)


def callback_class(entry) -> type | None:
    """The class a config callback entry names (``class_path``), an instance's class, or None."""
    if isinstance(entry, type):
        return entry
    path = getattr(entry, "class_path", None)
    if path is None and isinstance(entry, dict):
        path = entry.get("class_path")
    if not isinstance(path, str):
        return type(entry) if not isinstance(entry, dict) and entry is not None else None
    module, _, name = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError):
        return None  # jsonargparse reports an unknown class_path itself


def logging_off(logger) -> bool:
    """True for ``--trainer.logger false`` (or an empty logger list); None means the default."""
    return logger is False or (isinstance(logger, list | tuple) and len(logger) == 0)


def usable_callbacks(callbacks: list, enable_progress_bar, logger) -> tuple[list, list[str]]:
    """(callbacks to keep, names of those left out) under the trainer's flags.

    Args:
        callbacks: the trainer's ``callbacks`` config entries (class_path namespaces).
        enable_progress_bar: the trainer flag (False drops every ProgressBar callback).
        logger: the trainer's logger value (False drops the callbacks that need a logger).
    """
    keep, dropped = [], []
    for entry in callbacks:
        cls = callback_class(entry)
        unusable = cls is not None and (
            (enable_progress_bar is False and issubclass(cls, ProgressBar))
            or (logging_off(logger) and issubclass(cls, NEED_A_LOGGER))
        )
        if unusable:
            dropped.append(cls.__name__)
        else:
            keep.append(entry)
    return keep, dropped


class TrainerFlagsCLI(LightningCLI):
    """LightningCLI that leaves out callbacks whose prerequisite a trainer flag turned off."""

    def before_instantiate_classes(self) -> None:
        super().before_instantiate_classes()
        sub = getattr(self, "subcommand", None)
        config = self.config.get(sub, self.config) if sub else self.config
        trainer = config.get("trainer")
        if trainer is None or not trainer.get("callbacks"):
            return
        callbacks = trainer.callbacks
        callbacks = list(callbacks) if isinstance(callbacks, list | tuple) else [callbacks]
        keep, dropped = usable_callbacks(callbacks, trainer.get("enable_progress_bar"),
                                         trainer.get("logger"))
        if dropped:
            trainer.callbacks = keep
            rank_zero_info(f"left out {', '.join(dropped)}: switched off by "
                           f"trainer.enable_progress_bar / trainer.logger")
