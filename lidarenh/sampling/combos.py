"""Image combinations (the paper's comb_0..comb_6) as data, definable in YAML.

Image kinds, named as in the paper (Table "combinations"):

=========== ======================================================= ===========
kind        image                                                   needs
=========== ======================================================= ===========
rng         range image after gamma                                 range
sig         signal image after CLAHE (< p_thresh) and gamma         signal
rng_2r      rng super-resolved 2x                                   range, SR
sig_2r      sig super-resolved 2x                                   signal, SR
sig_c       sig colorized (RGB)                                     signal, colour
sig_2r_c    sig_2r colorized (RGB)                                  signal, SR, colour
=========== ======================================================= ===========

This module is the one definition of the paper's combinations (:data:`PAPER_COMBOS`) and the
extra ones (:data:`EXTRA_COMBOS`); configs pick them by name (``combos: [rng_only, rng_rng2r]``)
or, for new ones, define ``{name: [kind, ...]}`` (a YAML file may hold it under a top-level
``combos:`` key).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from lidarenh.errors import ConfigError, fail

# kind -> (frame channel it starts from, needs super-resolution, needs colorization)
IMAGE_KINDS: dict[str, tuple[str, bool, bool]] = {
    "rng": ("range", False, False),
    "sig": ("signal", False, False),
    "rng_2r": ("range", True, False),
    "sig_2r": ("signal", True, False),
    "sig_c": ("signal", False, True),
    "sig_2r_c": ("signal", True, True),
}

# The paper's Table "combinations"; EXTRA_COMBOS: native-only, range-only and SR-only ones.
PAPER_COMBOS: dict[str, tuple[str, ...]] = {
    "comb_0": ("rng", "sig", "sig_2r"),
    "comb_1": ("rng", "sig", "sig_c"),
    "comb_2": ("rng", "sig", "sig_2r_c"),
    "comb_3": ("rng", "sig", "sig_c", "sig_2r", "sig_2r_c"),
    "comb_4": ("rng", "rng_2r", "sig", "sig_c", "sig_2r", "sig_2r_c"),
    "comb_5": ("rng", "rng_2r", "sig_2r", "sig_2r_c"),
    "comb_6": ("rng", "rng_2r", "sig", "sig_2r_c"),
}
EXTRA_COMBOS: dict[str, tuple[str, ...]] = {
    "rng_sig": ("rng", "sig"),  # native images only: what runs without any model
    "rng_only": ("rng",),
    "rng_rng2r": ("rng", "rng_2r"),
    "rng_sig_sr": ("rng", "rng_2r", "sig", "sig_2r"),  # every native and SR image, no colour
}


@dataclass(frozen=True)
class Combination:
    """A named list of image kinds whose tracked keypoints are united into one sampled cloud."""

    name: str
    images: tuple[str, ...]

    def __post_init__(self) -> None:
        unknown = [k for k in self.images if k not in IMAGE_KINDS]
        if unknown or not self.images:
            raise ConfigError(
                f"combination {self.name!r}: expected image kinds from {', '.join(IMAGE_KINDS)}, "
                f"found {list(self.images)}"
            )

    @property
    def channels(self) -> set[str]:
        """Frame channels the combination needs (``range``, ``signal``)."""
        return {IMAGE_KINDS[k][0] for k in self.images}

    @property
    def needs_sr(self) -> bool:
        return any(IMAGE_KINDS[k][1] for k in self.images)

    @property
    def needs_colour(self) -> bool:
        return any(IMAGE_KINDS[k][2] for k in self.images)

    def missing(self, channels: set[str], have_sr: bool, have_colour: bool) -> str | None:
        """Why this combination cannot run (one phrase), or None when it can."""
        reasons = [f"channel {c} absent" for c in sorted(self.channels - channels)]
        if self.needs_sr and not have_sr:
            reasons.append("no super-resolution model")
        if self.needs_colour and not have_colour:
            reasons.append("no colorization model")
        return ", ".join(reasons) or None


def combos_from_mapping(mapping: dict | list[str]) -> list[Combination]:
    """``{name: [kind, ...]}`` (optionally under a ``combos`` key) -> Combinations, in order;
    a list of names picks built-in ones (:func:`paper_combos`)."""
    if isinstance(mapping, dict) and set(mapping) == {"combos"}:
        mapping = mapping["combos"]
    if isinstance(mapping, (list, tuple)):
        return combos_by_name(mapping)
    if not isinstance(mapping, dict):
        raise ConfigError(
            "combinations: expected a mapping name -> list of image kinds, "
            f"found {type(mapping).__name__}"
        )
    out = []
    for name, images in mapping.items():
        if isinstance(images, str):
            images = [images]
        out.append(Combination(str(name), tuple(images)))
    return out


def load_combos(path: str | Path) -> list[Combination]:
    """Read combinations from a YAML file (see module docstring)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise fail(path, "a YAML file of image combinations", type(exc).__name__) from None
    try:
        return combos_from_mapping(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def combos_by_name(names: list[str]) -> list[Combination]:
    """The built-in combinations called `names`, in that order; ConfigError for another name."""
    table = {c.name: c for c in paper_combos()}
    unknown = [n for n in names if n not in table]
    if unknown:
        raise ConfigError(
            f"combinations: expected names from {', '.join(table)}, found {unknown[0]!r}"
        )
    return [table[n] for n in names]


def paper_combos(with_extra: bool = True) -> list[Combination]:
    """comb_0..comb_6 (and the extra native and range-only ones) as Combinations."""
    table = {**PAPER_COMBOS, **(EXTRA_COMBOS if with_extra else {})}
    return combos_from_mapping(dict(table))
