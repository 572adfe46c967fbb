"""Benchmark: ms per scan (1 x 1 x 128 x 1024) of eager torch, TorchScript and onnxruntime.

For CARN x2 as configs/sr/carn_x2_range.yaml builds it (32 features, nearest skip) and the
small Colorizer preset (with the Lab -> sRGB composition the export carries), each model is
exported in both formats in this run (untrained weights: speed does not depend on them), then
the eager module and the two exported graphs (through lidarenh.runtime, as the sampler runs
them, padding included) are timed on the same scan-sized input, interleaved, best of
``--repeat`` runs. Ratios are eager / exported, so > 1 means the export is faster. All
backends use ``--threads`` CPU threads (default 1: the machine is shared).

    python eval/bench/bench_export.py [--repeat 5] [--threads 1] [--check-on RECORDING]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAB = ROOT / ".." / "shared" / "data" / "bags" / "os0-128-lab-2scans"


def make_checkpoints(folder: Path) -> dict[str, Path]:
    """CARN x2 (range, the carn_x2_range config's network) and the small Colorizer."""
    from dataclasses import asdict

    import torch

    from lidarenh.checkpoint import inference_spec
    from lidarenh.nets.carn import CARN
    from lidarenh.nets.colorizer import Colorizer
    from lidarenh.preprocess.colour import resolve_spec

    torch.manual_seed(0)
    carn = CARN(in_channels=1, features=32, scale=2, skip="nearest")
    colorizer = Colorizer.from_preset("small").eval()
    infos = {
        "carn_x2": (carn, inference_spec(
            "sr", carn, "net.", channel="range", scale=2, scales=[2],
            normalization={"channel": "range", "transform": "linear", "scale": 100.0})),
        "colorizer_small": (colorizer, inference_spec(
            "colorize", colorizer, "net.", spec=asdict(resolve_spec("lab")))),
    }
    paths = {}
    for name, (net, info) in infos.items():
        paths[name] = folder / f"{name}.ckpt"
        state = {f"net.{k}": v for k, v in net.state_dict().items()}
        torch.save({"state_dict": state, "lidarenh": info}, paths[name])
    return paths


def best_ms(fn, repeat: int) -> float:
    """Milliseconds of the fastest of `repeat` calls (least disturbed by other jobs)."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return 1e3 * best


def bench(name: str, checkpoint: Path, folder: Path, repeat: int, threads: int,
          check_on: Path | None) -> dict[str, float]:
    import numpy as np
    import torch

    from lidarenh.checkpoint import load_checkpoint
    from lidarenh.export import export_checkpoint, exportable
    from lidarenh.runtime import ExportedModel

    runners = {}
    for fmt in ("onnx", "torchscript"):
        result = export_checkpoint(checkpoint, fmt, folder / f"{name}-{fmt}", check_on=check_on)
        where = result.card["parity"]["input"]
        print(f"  {name} {fmt}: parity {result.max_abs_diff:.1e} on {where}")
        runners[fmt] = ExportedModel(result.out, threads=threads)
    net, _, kind = load_checkpoint(checkpoint)
    module, _ = exportable(net, kind)
    x = torch.rand(1, 1, 128, 1024, generator=torch.Generator().manual_seed(1))
    xn = x.numpy()

    def eager():
        with torch.inference_mode():
            module(x)

    calls = {"eager": eager, "torchscript": lambda: runners["torchscript"](xn),
             "onnxruntime": lambda: runners["onnx"](xn)}
    for fn in calls.values():  # warm up (first-call graph optimisation, allocations)
        fn()
    times = {k: float("inf") for k in calls}
    for _ in range(repeat):  # interleaved, so a busy moment hits every backend alike
        for k, fn in calls.items():
            times[k] = min(times[k], best_ms(fn, 1))
    assert np.isfinite(list(times.values())).all()
    return times


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--check-on", type=Path, default=LAB if LAB.exists() else None,
                        help="recording for the export parity check (default the lab bag)")
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory(prefix="bench-export-") as tmp:
        folder = Path(tmp)
        rows = {name: bench(name, path, folder, args.repeat, args.threads, args.check_on)
                for name, path in make_checkpoints(folder).items()}
    print(f"\nms per scan (1 x 1 x 128 x 1024), best of {args.repeat}, {args.threads} thread(s)")
    print(f"{'model':<18}{'eager':>10}{'torchscript':>13}{'onnxruntime':>13}"
          f"{'eager/ts':>10}{'eager/ort':>11}")
    for name, t in rows.items():
        print(f"{name:<18}{t['eager']:>10.1f}{t['torchscript']:>13.1f}{t['onnxruntime']:>13.1f}"
              f"{t['eager'] / t['torchscript']:>10.2f}{t['eager'] / t['onnxruntime']:>11.2f}")


if __name__ == "__main__":
    main()
