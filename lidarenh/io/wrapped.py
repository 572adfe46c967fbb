"""A recording that wraps another: the Recording protocol by delegation, one frame hook.

Wrappers that change one thing about a recording (its signal's gain, its ground truth from a
side file) subclass :class:`WrappedRecording` and override :meth:`~WrappedRecording.frame`,
``ground_truth`` or :meth:`~WrappedRecording.describe`; everything else, reader-specific
extras included (topic, close, gt_tolerance_s, ...), passes through to the wrapped recording.
"""

from __future__ import annotations

from collections.abc import Iterator

from lidarenh.io.frame import LidarFrame


class WrappedRecording:
    """`recording` as it is; subclasses change what they need."""

    def __init__(self, recording):
        self._recording = recording
        self.path = recording.path
        self.geometry = recording.geometry

    @property
    def ground_truth(self):
        return self._recording.ground_truth

    def frame(self, frame: LidarFrame) -> LidarFrame:
        """Each frame read through the wrapper (default: unchanged)."""
        return frame

    def __len__(self) -> int:
        return len(self._recording)

    def __getitem__(self, index: int) -> LidarFrame:
        return self.frame(self._recording[index])

    def __iter__(self) -> Iterator[LidarFrame]:
        return (self.frame(frame) for frame in self._recording)

    def describe(self) -> dict:
        return dict(self._recording.describe())

    def __getattr__(self, name: str):
        if name.startswith("__") or name == "_recording":
            raise AttributeError(name)
        return getattr(self._recording, name)
