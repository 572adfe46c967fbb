"""Bad model values in a training config become one sentence naming the config key.

The networks and colour specs check their arguments with a plain ValueError (they are usable
without any config system). Under ``train/*.py`` such a ValueError would reach the user as a
jsonargparse/Lightning traceback; :class:`ConfigCheckedCLI` turns it into a
:class:`~lidarenh.errors.ConfigError` that names the key it came from, e.g. ``"config key
model.net.init_args.features (30): features (30) must be divisible by groups (4)"``.

Only ValueErrors raised by lidarenh's own argument checks are converted (the innermost frame
is a constructor, ``__post_init__`` or spec resolver in :mod:`lidarenh.nets` or
:mod:`lidarenh.preprocess.colour`); any other ValueError is a bug and keeps its traceback.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager

from lightning.pytorch.cli import LightningCLI

from lidarenh.errors import ConfigError

# where lidarenh checks the values a config gives, and the functions that do it
CHECKING_MODULES = ("lidarenh.nets.", "lidarenh.preprocess.colour")
CHECKING_FUNCTIONS = {"__init__", "__post_init__", "resolve_spec", "from_preset"}


def flat_items(config, prefix: str = "") -> Iterator[tuple[str, object]]:
    """(dotted key, value) of every leaf of a nested jsonargparse Namespace / dict / list."""
    items = vars(config).items() if hasattr(config, "__dict__") else (
        config.items() if isinstance(config, dict) else None)
    if items is None:
        yield prefix, config
        return
    for key, value in items:
        if key.startswith("__"):  # jsonargparse's __path__, __default_config__
            continue
        yield from flat_items(value, f"{prefix}.{key}" if prefix else key)


def checking_frame(exc: ValueError):
    """The innermost traceback frame if it is one of lidarenh's argument checks, else None."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    if tb is None:
        return None
    frame = tb.tb_frame
    module = frame.f_globals.get("__name__", "")
    if frame.f_code.co_name in CHECKING_FUNCTIONS and module.startswith(CHECKING_MODULES):
        return frame
    return None


def config_key(config, exc: ValueError, frame) -> str | None:
    """The config key whose value `exc` complains about, or None when none can be told.

    Keys under the ``class_path`` of the class that raised are preferred; among them the one
    whose name (or value) the message mentions first.
    """
    items = [(k, v) for k, v in flat_items(config) if v is not None and not isinstance(v, bool)]
    owner = frame.f_locals.get("self", frame.f_locals.get("cls"))
    owner = owner if isinstance(owner, type) else type(owner) if owner is not None else None
    prefix = None
    if owner is not None:
        class_path = f"{owner.__module__}.{owner.__qualname__}"
        prefix = next((k[: -len(".class_path")] for k, v in items
                       if k.endswith(".class_path") and v == class_path), None)
        if prefix is not None:
            items = [(k, v) for k, v in items if k.startswith(prefix + ".init_args.")]
    text, n = str(exc), len(str(exc))
    found = []  # (rank, key): name and value in the message, then value only, then name only
    for key, value in items:
        leaf = key.rsplit(".", 1)[-1]
        named = re.search(rf"\b{re.escape(leaf)}\b", text)
        shown = isinstance(value, str | int | float) and re.search(
            rf"(?<![\w.]){re.escape(str(value))}(?![\w.])", text)
        if named and shown:
            found.append((min(named.start(), shown.start()), key))
        elif shown and isinstance(value, str):  # e.g. "unknown colour spec 'hsv'"
            found.append((n + shown.start(), key))
        elif named and prefix is not None:  # e.g. a list value: "mean_shift needs 1 values"
            found.append((2 * n + named.start(), key))
    if found:
        return min(found)[1]
    return prefix


@contextmanager
def model_value_errors(config) -> Iterator[None]:
    """Re-raise lidarenh's argument-check ValueErrors as one ConfigError naming the key."""
    try:
        yield
    except ValueError as exc:
        frame = checking_frame(exc)
        if frame is None:
            raise
        key = config_key(config, exc, frame)
        values = dict(flat_items(config))
        where = (f"config key {key} ({values[key]})" if key in values
                 else f"config key {key}" if key else "the model config")
        raise ConfigError(f"{where}: {' '.join(str(exc).split())}") from None


class ConfigCheckedCLI(LightningCLI):
    """LightningCLI whose bad model values are one ConfigError sentence, not a traceback."""

    def _active_config(self):
        sub = getattr(self, "subcommand", None)
        return self.config.get(sub, self.config) if sub else self.config

    def instantiate_classes(self) -> None:
        with model_value_errors(self._active_config()):
            super().instantiate_classes()

    def _run_subcommand(self, subcommand: str) -> None:
        # some values (a colour spec name) are only resolved when the datamodule sets up
        with model_value_errors(self._active_config()):
            super()._run_subcommand(subcommand)
