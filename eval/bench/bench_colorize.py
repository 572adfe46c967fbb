"""Colorizer inference speed and memory:
``python eval/bench/bench_colorize.py [--presets tiny small]``.

For each preset and image size (128 x 1024 and 256 x 2048 by default) it prints, in one run:
parameters, ms per image with spectral norm as trained (parametrized, eval mode), ms per image
after :func:`remove_spectral_norm` (the export form) and their ratio, ms of the paper's
preprocessing of the same image (CLAHE + gamma, the baseline every colour image pays anyway)
and peak memory of the forward pass (CUDA: max allocated; CPU: growth of the process's peak
RSS, each case in a fresh process so cases do not hide each other's peaks).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import resource
import statistics
import sys
import time


def _time(fn, reps: int) -> float:
    """Median ms of `reps` calls after one warm-up call."""
    fn()
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def _case(preset: str, hw: tuple[int, int], reps: int, device: str, threads: int, queue) -> None:
    import numpy as np
    import torch

    from lidarenh.nets.colorizer import Colorizer, remove_spectral_norm
    from lidarenh.preprocess.paper import preprocess_signal

    torch.set_num_threads(threads)
    torch.manual_seed(0)
    net = Colorizer.from_preset(preset).to(device).eval()
    params = sum(p.numel() for p in net.parameters())
    x = torch.rand(1, 1, *hw, device=device)
    sync = torch.cuda.synchronize if device == "cuda" else (lambda: None)

    def forward():
        with torch.inference_mode():
            net(x)
        sync()

    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # MB (Linux: KiB)
    if device == "cuda":
        torch.cuda.reset_peak_memory_stats()
    ms_sn = _time(forward, reps)
    peak = (torch.cuda.max_memory_allocated() / 2**20 if device == "cuda"
            else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - rss0)
    remove_spectral_norm(net)
    ms_export = _time(forward, reps)
    signal = (np.random.default_rng(0).gamma(2.0, 50.0, hw)).astype(np.float32)
    ms_prep = _time(lambda: preprocess_signal(signal), reps)
    queue.put((preset, hw, params, ms_sn, ms_export, ms_prep, peak))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["tiny", "small"],
                        help="Colorizer presets (tiny, small, deoldify)")
    parser.add_argument("--sizes", nargs="+", default=["128x1024", "256x2048"])
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="CPU threads (torch)")
    parser.add_argument("--device", default="cuda" if _has_cuda() else "cpu")
    args = parser.parse_args(argv)
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes]
    ctx = mp.get_context("spawn")
    print(f"device {args.device}, {args.threads} thread(s), median of {args.reps}")
    print(f"{'preset':9} {'size':>9} {'params':>10} {'ms (SN)':>9} {'ms export':>10} "
          f"{'SN/export':>9} {'ms prep':>8} {'net/prep':>8} {'peak MB':>8}")
    for preset in args.presets:
        for hw in sizes:
            queue = ctx.Queue()
            proc = ctx.Process(target=_case,
                               args=(preset, hw, args.reps, args.device, args.threads, queue))
            proc.start()
            result = queue.get()
            proc.join()
            _, _, params, ms_sn, ms_export, ms_prep, peak = result
            print(f"{preset:9} {hw[0]:>4}x{hw[1]:<4} {params:>10,} {ms_sn:>9.1f} "
                  f"{ms_export:>10.1f} {ms_sn / ms_export:>9.2f} {ms_prep:>8.1f} "
                  f"{ms_export / ms_prep:>8.1f} {peak:>8.0f}")
    return 0


def _has_cuda() -> bool:
    import torch

    return torch.cuda.is_available()


if __name__ == "__main__":
    sys.exit(main())
