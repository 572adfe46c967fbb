"""Where the enhancement models run: ``cpu``, ``cuda`` or ``auto`` (CUDA when present).

``auto`` picks CUDA when torch sees a GPU (checkpoints) or onnxruntime offers its CUDA
execution provider (exported ONNX folders), else the CPU; ``cuda`` asked for on a machine
without one is one sentence, not a silent fall-back.
"""

from __future__ import annotations

from lidarenh.errors import ConfigError

DEVICES = ("auto", "cpu", "cuda")


def _torch_cuda() -> bool:
    import torch

    return bool(torch.cuda.is_available())


def _ort_cuda() -> bool:
    try:
        import onnxruntime as ort
    except ImportError:
        return False
    return "CUDAExecutionProvider" in ort.get_available_providers()


def resolve_device(device: str, backend: str = "torch") -> str:
    """``cpu`` or ``cuda`` for `backend` ("torch" / "onnx") from a setting of :data:`DEVICES`."""
    if device not in DEVICES:
        raise ConfigError(f"device: expected one of {', '.join(DEVICES)}, found {device!r}")
    if device == "cpu":
        return "cpu"
    present = _ort_cuda() if backend == "onnx" else _torch_cuda()
    if device == "cuda" and not present:
        what = "onnxruntime's CUDAExecutionProvider (onnxruntime-gpu)" if backend == "onnx" \
            else "a CUDA GPU visible to torch"
        raise ConfigError(f"device: cuda asks for {what}, found none on this machine")
    return "cuda" if present else "cpu"


def ort_providers(device: str) -> list[str]:
    """onnxruntime execution providers for a resolved device."""
    if device == "cuda":
        return ["CUDAExecutionProvider", "CPUExecutionProvider"]
    return ["CPUExecutionProvider"]
