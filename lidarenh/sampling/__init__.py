"""Keypoint sampling (the paper's Algorithm 1): ``from lidarenh.sampling import Sampler``."""


def __getattr__(name: str):
    # lazy, so importing lidarenh.sampling.combos does not load OpenCV and the detectors
    if name == "Sampler":
        from lidarenh.sampling.sampler import Sampler

        return Sampler
    raise AttributeError(f"module 'lidarenh.sampling' has no attribute {name!r}")
