"""Fuzz cases for every input kind, run in worker processes (see tests/test_fuzz.py).

A case is (kind, mode, seed, index): the worker builds its bytes from the kind's base file
(a real shared recording, or a small file made from one) with a seeded numpy RNG, writes them
where the reader expects such a file, and runs the reader. The outcome is ``"ok"``,
``"lidarenh"`` (a LidarEnhError: the expected refusal) or ``"other: <type>: <message>"``.

Modes:
    random: random bytes (half of them after the real file's first bytes, so the magic
        number passes and the parser behind it gets garbage);
    truncate: the base file cut at a random length;
    flip: the base file with a few random bytes overwritten (slow variant only).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MODES = ("random", "truncate", "flip")


@dataclass(frozen=True)
class Kind:
    """One input kind: its base file, the name a fuzzed copy gets, and the reader to run.

    Attributes:
        name: kind label ("bag", "db3", ...).
        base: the file whose bytes are fuzzed.
        target: relative path of the fuzzed file inside the case folder.
        beside: other files copied next to it unchanged (metadata.yaml, sensor JSON, card).
        reader: "recording" (open_recording + frame 0), "images" (PNG folder, image 0),
            "checkpoint" (load_checkpoint) or "exported" (the ONNX runtime).
        opens: relative path handed to the reader ("" = the case folder itself).
    """

    name: str
    base: str
    target: str
    beside: tuple[str, ...] = ()
    reader: str = "recording"
    opens: str | None = None


def case_bytes(base: bytes, mode: str, rng: np.random.Generator) -> bytes:
    """The fuzzed content of one case."""
    if mode == "random":
        tail = rng.integers(0, 256, int(rng.integers(0, 4096)), dtype=np.uint8).tobytes()
        keep = int(rng.integers(1, min(len(base), 1024) + 1)) if rng.random() < 0.5 else 0
        return base[:keep] + tail
    if mode == "truncate":
        return base[: int(rng.integers(0, len(base)))]
    data = bytearray(base)
    for _ in range(int(rng.integers(1, 9))):
        data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
    return bytes(data)


_BASES: dict[str, bytes] = {}


def run_case(kind: Kind, mode: str, seed: int, index: int) -> str:
    """Build and read one case in a fresh folder; the outcome string (see module docstring)."""
    from lidarenh.errors import LidarEnhError

    if kind.base not in _BASES:
        _BASES[kind.base] = Path(kind.base).read_bytes()
    rng = np.random.default_rng([seed, index, MODES.index(mode)])
    folder = Path(tempfile.mkdtemp(prefix=f"fuzz-{kind.name}-"))
    try:
        target = folder / kind.target
        target.parent.mkdir(parents=True, exist_ok=True)
        for other in kind.beside:
            shutil.copy(other, target.parent / Path(other).name)
        target.write_bytes(case_bytes(_BASES[kind.base], mode, rng))
        if kind.reader == "exported":
            _card_for(target)
        try:
            _read(kind, folder / (kind.opens if kind.opens is not None else kind.target))
        except LidarEnhError:
            return "lidarenh"
        except Exception as exc:  # the point of the fuzz test: report, don't crash the worker
            where = traceback.extract_tb(exc.__traceback__)[-1]
            text = " ".join(str(exc).split())[:160]
            return f"other: {type(exc).__name__}: {text} (at {where.filename}:{where.lineno})"
        return "ok"
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _card_for(model_path: Path) -> None:
    """Give the fuzzed model the checksum its card records, so the runtime really loads it."""
    import json

    from lidarenh.runtime import sha256_file

    card_path = model_path.parent / "model.json"
    card = json.loads(card_path.read_text())
    card["sha256"] = sha256_file(model_path)
    card_path.write_text(json.dumps(card))


def _read(kind: Kind, path: Path) -> None:
    """Run the kind's reader on `path` as far as a user's first use would go."""
    if kind.reader == "recording":
        from lidarenh.io.sources import open_recording

        recording = open_recording(path)
        if len(recording):
            recording[0]
    elif kind.reader == "images":
        from lidarenh.io.images import ImageFolder

        ImageFolder({"path": str(path), "channel": "signal", "scale": 256}).image(0, "signal")
    elif kind.reader == "checkpoint":
        from lidarenh.checkpoint import load_checkpoint

        load_checkpoint(path)
    else:
        from lidarenh.runtime import load_exported

        model = load_exported(path)
        model(np.full((16, 64), 500.0, np.float32), np.ones((16, 64), bool))


def init_worker() -> None:
    """One thread per worker: the machine is shared."""
    os.environ["OMP_NUM_THREADS"] = "1"
    os.environ.setdefault("MPLBACKEND", "Agg")
