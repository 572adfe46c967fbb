"""Settings of a downstream-score run: recordings, model sets, keypoints, KISS-ICP.

Plain dataclasses from plain values (their typed fields are the YAML schema of
``eval/odometry.py``), and :func:`build_enhancer`, which loads a model set's checkpoints.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lidarenh.runtime import ExportedColorizer, ExportedSuperResolver
from lidarenh.sampling.enhance import Enhancer, load_colorizer, load_super_resolver


@dataclass
class RecordingSpec:
    """One recording to evaluate.

    Attributes:
        path: bag file / ROS2 folder / pcap / osf / cloud folder (anything open_recording reads).
        name: column name in the tables (default: the file name).
        ground_truth: side file with poses (TUM, KITTI, ...) overriding the recording's own.
        max_scans: evaluate only the first scans (None = all).
        first_scan: evaluate from this scan on (0 = the first), e.g. the scans a model held
            out; ``max_scans`` then counts from here.
        stride: evaluate every stride-th scan from ``first_scan`` (1 = every scan); KISS-ICP
            then sees stride times the motion between scans.
        gt_tolerance_s: largest gap between a scan stamp and the ground truth.
        signal_channel: frame channel used as the paper's signal image for this recording
            (None: ``sampling.signal_channel``), e.g. ``reflectivity`` for Ouster's
            low-bandwidth profile, which records no signal.
        options: extra keyword arguments for open_recording (topic, layout, metadata...).
        allow_unit_mismatch: run SR models on a channel far outside their training values
            (lidarenh.sampling.units) instead of refusing the recording.
    """

    path: str
    name: str | None = None
    ground_truth: str | None = None
    max_scans: int | None = None
    first_scan: int = 0
    stride: int = 1
    gt_tolerance_s: float = 0.05
    signal_channel: str | None = None
    options: dict = field(default_factory=dict)
    allow_unit_mismatch: bool = False

    @property
    def label(self) -> str:
        return self.name or Path(self.path).name


@dataclass
class ModelSpec:
    """A set of enhancement models scored together.

    Each model is a training checkpoint (a ``.ckpt`` file, run with torch) or a folder written
    by ``lidarenh export`` (ONNX / TorchScript with its model.json, run without training code).

    Attributes:
        name: row-group name in the tables and the leaderboard.
        sr: SR checkpoints or exported folders; each super-resolves the channel it was
            trained on.
        colorizer: colorization checkpoint or exported folder, or None.
    """

    name: str = "native"
    sr: list[str] = field(default_factory=list)
    colorizer: str | None = None


@dataclass
class SamplingSettings:
    """Keypoints: detector name (keypoints.DETECTORS), per-plane cap, ALIKED weights file and
    score threshold (None: 0.2), optional MNN descriptor-distance bound, optional cosine MNN
    bound for float descriptors (ALIKED: the paper's 0.8; ORB stays Hamming), the frame
    channel used as the paper's signal, ORB's scale levels (None: OpenCV's 8; fewer cost
    less), and the name its rows carry when a run has several (`label`, default the
    detector's: two entries of one detector at two caps need two labels)."""

    detector: str = "orb"
    max_keypoints: int = 500
    weights: str | None = None
    max_distance: float | None = None
    detection_threshold: float | None = None
    min_similarity: float | None = None
    signal_channel: str = "signal"
    preprocess: dict = field(default_factory=dict)
    pyramid_levels: int | None = None
    label: str | None = None

    @property
    def name(self) -> str:
        """The name of this detector setting in the tables: `label`, else the detector."""
        return self.label or self.detector


@dataclass
class OdometrySettings:
    """KISS-ICP settings shared by every method (None voxel size = max_range / 100, as KISS).

    `threads`: KISS-ICP registration threads per recording; 1 (default) makes every table
    bit-reproducible (recordings already run in parallel processes), 0 = every core.
    """

    max_range: float = 100.0
    min_range: float = 0.0
    voxel_size: float | None = None
    deskew: bool = True
    threads: int = 1

    @property
    def voxel(self) -> float:
        return self.voxel_size if self.voxel_size else self.max_range / 100.0


def _load(path: str, kind: str, threads: int | None, device: str):
    """A checkpoint file or an exported folder of `kind` ("sr" / "colorize") as a model."""
    if Path(path).is_dir():  # these check the kind on the card themselves
        exported = ExportedSuperResolver if kind == "sr" else ExportedColorizer
        return exported(path, threads, device)
    return (load_super_resolver if kind == "sr" else load_colorizer)(path, device)


def build_enhancer(
    model: ModelSpec, sampling: SamplingSettings, threads: int | None = None,
    device: str = "cpu",
) -> Enhancer:
    """Load a model set's checkpoints or exported folders (wrong kind / unreadable ->
    LidarEnhError). `threads`: onnxruntime threads of exported ONNX models (None = all);
    `device`: where they run (lidarenh.devices: cpu, cuda, auto)."""
    resolvers = {}
    for path in model.sr:
        sr = _load(path, "sr", threads, device)
        resolvers[sr.channel] = sr
    colorizer = _load(model.colorizer, "colorize", threads, device) if model.colorizer else None
    return Enhancer(resolvers, colorizer, sampling.signal_channel, dict(sampling.preprocess))
