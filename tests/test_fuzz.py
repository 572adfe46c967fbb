"""Fuzz every input kind: random bytes and truncations give a LidarEnhError, nothing else.

For each kind (bag, db3, pcap, osf, pcd, compressed pcd, ply, bin, png, ckpt, onnx) seeded
random byte strings and truncations of a real file go through the reader a user would hit
(``open_recording`` + frame 0, the image-folder reader, ``load_checkpoint``, the exported-model
runtime). Each case runs in a worker process and must finish within CASE_TIMEOUT_S, so a hang
fails the test instead of blocking it. The fast variant runs 200 cases per kind; the slow one
700 per kind, 100 of them with a few bytes overwritten.
"""

from __future__ import annotations

import multiprocessing

import numpy as np
import pytest

from tests.conftest import DATA, shared_path
from tests.fuzzing import Kind, init_worker, run_case

CASE_TIMEOUT_S = 60  # generous on a shared 2-core machine; a reader loop would never return
SEED = 20260216


def small_cloud_files(folder):
    """A binary PLY, a KITTI .bin and an LZF-compressed PCD of 20 k points of a real scan."""
    from lidarenh.io.clouds.files import read_cloud
    from lidarenh.io.clouds.pcd import write_pcd

    cloud = read_cloud(shared_path("spinning/kitti-raw-intensity/clouds/0000000000.pcd"))
    cloud = cloud[np.linspace(0, len(cloud) - 1, 20_000).astype(int)]
    xyzi = np.stack([cloud[n].astype(np.float32) for n in ("x", "y", "z", "intensity")], -1)
    xyzi.tofile(folder / "scan.bin")
    header = ("ply\nformat binary_little_endian 1.0\ncomment fuzz base\n"
              f"element vertex {len(xyzi)}\nproperty float x\nproperty float y\n"
              "property float z\nproperty float intensity\nend_header\n")
    (folder / "scan.ply").write_bytes(header.encode() + xyzi.tobytes())
    points = np.zeros(len(xyzi), [("x", "f4"), ("y", "f4"), ("z", "f4"), ("intensity", "f4")])
    for i, name in enumerate(("x", "y", "z", "intensity")):
        points[name] = xyzi[:, i]
    write_pcd(folder / "lzf.pcd", points, data="binary_compressed")


def model_files(folder):
    """A small SR checkpoint and its ONNX export (the parity check on a real pcap scan)."""
    from lidarenh.export import export_checkpoint
    from tests.export.models import sr_checkpoint

    ckpt = sr_checkpoint(folder / "sr.ckpt", channel="range", features=8)
    pcap = shared_path("ouster/OS-0-32-U1_v2.2.0_1024x10.pcap")
    return ckpt, export_checkpoint(ckpt, "onnx", folder / "onnx", check_on=pcap).out


@pytest.fixture(scope="module")
def kinds(tmp_path_factory):
    """Every fuzzed kind, with its base file."""
    folder = tmp_path_factory.mktemp("fuzz-bases")
    small_cloud_files(folder)
    ckpt, onnx = model_files(folder)
    lab = shared_path("bags/os0-128-lab-2scans")
    ouster = DATA / "ouster"
    balm = shared_path("real/balm-os0-64-70scans/clouds")
    png = shared_path("real/tiers-os0-128-signal-png/image_0000.png")
    return [
        Kind("bag", str(shared_path("bags/os1-128-city-3scans.bag")), "city.bag"),
        Kind("db3", str(lab / "os0-128-lab-2scans.db3"), "lab/os0-128-lab-2scans.db3",
             beside=(str(lab / "metadata.yaml"),), opens="lab"),
        Kind("pcap", str(ouster / "OS-0-32-U1_v2.2.0_1024x10.pcap"), "os0-32.pcap",
             beside=(str(ouster / "OS-0-32-U1_v2.2.0_1024x10.json"),),
             opens="os0-32.pcap"),
        Kind("osf", str(ouster / "OS-1-128_v2.3.0_1024x10_lb_n3.osf"), "city.osf"),
        Kind("pcd", str(next(iter(sorted(balm.glob("*.pcd"))))), "1630577758.569490.pcd"),
        Kind("pcd-lzf", str(folder / "lzf.pcd"), "scan.pcd"),
        Kind("ply", str(folder / "scan.ply"), "scan.ply"),
        Kind("bin", str(folder / "scan.bin"), "scan.bin"),
        Kind("png", str(png), "images/image_0000.png", reader="images", opens="images"),
        Kind("ckpt", str(ckpt), "sr.ckpt", reader="checkpoint"),
        Kind("onnx", str(onnx / "model.onnx"), "model/model.onnx",
             beside=(str(onnx / "model.json"),), reader="exported", opens="model"),
    ]


def run_cases(cases: list[tuple[Kind, str, int]]) -> dict[str, list[str]]:
    """Outcome strings per kind; a case running past CASE_TIMEOUT_S fails the test."""
    context = multiprocessing.get_context("spawn")  # no forked torch/OpenMP state
    pool = context.Pool(2, initializer=init_worker)
    try:
        pending = [(kind, mode, i, pool.apply_async(run_case, (kind, mode, SEED, i)))
                   for kind, mode, i in cases]
        outcomes: dict[str, list[str]] = {}
        for kind, mode, i, result in pending:
            try:
                outcome = result.get(timeout=CASE_TIMEOUT_S)
            except multiprocessing.TimeoutError:
                pytest.fail(f"{kind.name} {mode} case {i} (seed {SEED}) did not finish in "
                            f"{CASE_TIMEOUT_S} s: a reader hangs on it")
            outcomes.setdefault(kind.name, []).append(f"{mode} {i}: {outcome}")
        return outcomes
    finally:
        pool.terminate()
        pool.join()


def check(outcomes: dict[str, list[str]], per_kind: int) -> None:
    crashes = [f"{kind} {line}" for kind, lines in outcomes.items() for line in lines
               if ": other: " in line]
    assert not crashes, f"{len(crashes)} cases raised something else than LidarEnhError:\n" + \
        "\n".join(crashes[:40])
    assert all(len(lines) == per_kind for lines in outcomes.values())


def test_fuzz_every_kind_fast(kinds):
    cases = [(kind, mode, i) for kind in kinds for mode in ("random", "truncate")
             for i in range(100)]
    outcomes = run_cases(cases)
    check(outcomes, 200)
    assert sorted(outcomes) == sorted(k.name for k in kinds)


@pytest.mark.slow
def test_fuzz_every_kind_slow(kinds):
    counts = {"random": 300, "truncate": 300, "flip": 100}  # a flipped file often reads whole
    cases = [(kind, mode, 1000 + i) for kind in kinds for mode, n in counts.items()
             for i in range(n)]
    check(run_cases(cases), sum(counts.values()))
