"""Image preprocessing: per-channel normalisation, SR degradations, paper preprocessing, colour."""

from lidarenh.preprocess.degrade import (
    DEGRADATIONS,
    Degrade,
    crop_to_multiple,
    degrade,
    scale_factors,
)
from lidarenh.preprocess.normalize import DEFAULT_NORMS, ChannelNorm, denormalize, normalize

__all__ = [
    "DEFAULT_NORMS",
    "DEGRADATIONS",
    "ChannelNorm",
    "Degrade",
    "crop_to_multiple",
    "degrade",
    "denormalize",
    "normalize",
    "scale_factors",
]
