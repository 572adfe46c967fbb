"""Image preprocessing: per-channel normalisation, SR degradations, paper preprocessing, colour."""

from lidarenh.preprocess.colour import (
    SPECS,
    ColourSpec,
    PseudoColour,
    colourfulness,
    pseudo_colour,
)
from lidarenh.preprocess.degrade import (
    DEGRADATIONS,
    Degrade,
    crop_to_multiple,
    degrade,
    scale_factors,
)
from lidarenh.preprocess.normalize import DEFAULT_NORMS, ChannelNorm, denormalize, normalize
from lidarenh.preprocess.paper import paper_preprocess, preprocess_range, preprocess_signal

__all__ = [
    "DEFAULT_NORMS",
    "DEGRADATIONS",
    "SPECS",
    "ChannelNorm",
    "ColourSpec",
    "Degrade",
    "PseudoColour",
    "colourfulness",
    "crop_to_multiple",
    "degrade",
    "denormalize",
    "normalize",
    "paper_preprocess",
    "preprocess_range",
    "preprocess_signal",
    "pseudo_colour",
    "scale_factors",
]
