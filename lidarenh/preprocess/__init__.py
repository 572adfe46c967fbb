"""Image preprocessing: per-channel normalisation, SR degradations, paper preprocessing, colour.

The names below are imported from their submodule on first use (PEP 562), so that
``lidarenh.preprocess.paper`` (numpy, OpenCV and numba only, what an exported-model sampler
needs) does not pull in torch and kornia through this package.
"""

from __future__ import annotations

import importlib

_WHERE = {
    "colour": ("SPECS", "ColourSpec", "PseudoColour", "colourfulness", "pseudo_colour"),
    "degrade": ("DEGRADATIONS", "Degrade", "crop_to_multiple", "degrade", "scale_factors"),
    "normalize": ("DEFAULT_NORMS", "ChannelNorm", "denormalize", "normalize"),
    "paper": ("paper_preprocess", "preprocess_range", "preprocess_signal"),
}
_MODULE = {name: module for module, names in _WHERE.items() for name in names}

__all__ = sorted(_MODULE)


def __getattr__(name: str):
    if name not in _MODULE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_MODULE[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
