"""Where the models run (lidarenh.devices): cpu, cuda, auto; cuda without a GPU says so."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.devices import ort_providers, resolve_device
from lidarenh.errors import ConfigError
from tests.conftest import ROOT, shared_path, tool

CUDA = torch.cuda.is_available()


def test_auto_picks_cuda_only_when_torch_sees_a_gpu():
    assert resolve_device("cpu") == "cpu"
    assert resolve_device("auto") == ("cuda" if CUDA else "cpu")
    assert ort_providers("cpu") == ["CPUExecutionProvider"]
    assert ort_providers("cuda")[0] == "CUDAExecutionProvider"


def test_an_unknown_device_is_one_sentence():
    with pytest.raises(ConfigError, match="device: expected one of auto, cpu, cuda, found 'tpu'"):
        resolve_device("tpu")


@pytest.mark.skipif(CUDA, reason="this machine has a CUDA GPU")
def test_cuda_without_a_gpu_stops_the_judge_before_any_work(tmp_path, capsys):
    pcap = shared_path("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap")
    rc = tool("odometry").cli_main([
        f"--recordings=[{{path: {pcap}}}]", f"--out={tmp_path / 'res'}", "--device=cuda",
        f"--models=[{{name: m, sr: [{ROOT / 'checkpoints/reference/sr-range-x2.ckpt'}]}}]",
    ])
    assert rc == 2 and not (tmp_path / "res").exists()
    err = capsys.readouterr().err
    assert "device: cuda asks for a CUDA GPU visible to torch, found none" in err


def test_a_checkpoint_on_the_resolved_device_gives_the_cpu_result():
    from lidarenh.sampling.enhance import load_super_resolver

    path = ROOT / "checkpoints/reference/sr-range-x2.ckpt"
    image = np.random.default_rng(0).uniform(1, 30, (32, 64)).astype(np.float32)
    valid = image > 3
    cpu = load_super_resolver(path, "cpu")(image, valid)
    auto = load_super_resolver(path, "auto")(image, valid)
    assert cpu.shape == (64, 128) and np.allclose(cpu, auto, atol=1e-3)
