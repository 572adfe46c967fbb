"""Benchmark super-resolution: training samples/s and ms per full scan, CARN vs CARN-M vs EdgeSR.

    python eval/bench/bench_sr.py                # CPU: all variants, a few iterations each
    python eval/bench/bench_sr.py --no-compile   # skip torch.compile (its first call compiles)
    python eval/bench/bench_sr.py --nets carn32 edge --no-compile   # the edge-keeping model vs CARN

In one run it measures, for CARN (64 features), CARN-M (64 features, groups 4), two range
models (``carn32``: CARN, 32 features, bicubic skip, as configs/sr/carn_x2_range.yaml;
``edge``: EdgeSR, 32 features, 3x3 candidates and the planar one, as
configs/models/sr-range-x2.yaml) and bicubic interpolation
(the baseline every ratio is against):

- training: samples/s of forward + masked L1 + backward + AdamW step on batches of HR crops
  (default 8 x 64 x 256, LR 32 x 128), eager vs channels_last vs torch.compile;
- inference: ms per full 128 x 1024 scan -> 256 x 2048 with azimuth wrap-around, whole-scan
  vs 256-column tiles, eager vs channels_last vs torch.compile;
- peak memory of each measurement: CUDA max allocated when on a GPU, else the growth of the
  process's peak resident set (each measurement runs in a fresh process so peaks do not mix).

Prints one table; ratios are against bicubic (inference) and the first network eager (training),
and a last line with EdgeSR against the CARN of the same width.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import resource
import sys
import time

NETS = ("carn", "carn_m", "carn32", "edge")


def build(name: str):
    from lidarenh.nets.carn import CARN, CARNM
    from lidarenh.nets.edge_sr import EdgeSR

    return {
        "carn": lambda: CARN(features=64),
        "carn_m": lambda: CARNM(features=64, groups=4),
        "carn32": lambda: CARN(features=32, skip="bicubic"),
        # as checkpoints/reference/sr-range-x2.ckpt (configs/models/sr-range-x2.yaml)
        "edge": lambda: EdgeSR(features=32, residual=0.0, plane=True, plane_tolerance=0.1,
                               plane_prior=0.3),
    }[name]()


def prepare(net, variant: str, device, example):
    """Apply a variant ('eager', 'channels_last', 'compile') to a network; returns a callable."""
    import torch

    net = net.to(device)
    if variant == "channels_last":
        net = net.to(memory_format=torch.channels_last)
    if variant == "compile":
        return torch.compile(net)
    return net


def peak_rss_mb() -> float:
    """Peak resident set of this process in MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def measure(kind: str, name: str, variant: str, args: dict, queue) -> None:
    """Run one measurement (in its own process) and put (seconds per item, peak MiB) on queue."""
    import torch

    from lidarenh.nets.carn import upsample_image
    from lidarenh.nets.tiled import upsample_wrapped
    from lidarenh.training.metrics import masked_l1

    torch.set_num_threads(args["threads"])
    torch.manual_seed(0)
    device = torch.device(args["device"])
    cuda = device.type == "cuda"
    base_rss = peak_rss_mb()
    memory_format = torch.channels_last if variant == "channels_last" else torch.contiguous_format

    def sync():
        if cuda:
            torch.cuda.synchronize()

    try:
        if kind == "train":
            b, h, w = args["batch"], args["crop"][0], args["crop"][1]
            lr = torch.rand(b, 1, h // 2, w // 2, device=device).to(memory_format=memory_format)
            hr = torch.rand(b, 1, h, w, device=device)
            mask = torch.rand(b, 1, h, w, device=device) > 0.2
            net = build(name)
            params = list(net.parameters())
            step_net = prepare(net, variant, device, lr)
            opt = torch.optim.AdamW(params, lr=1e-4)

            def step():
                opt.zero_grad(set_to_none=True)
                loss = masked_l1(step_net(lr), hr, mask)
                loss.backward()
                opt.step()

            items = b
        else:
            lr = torch.rand(1, 1, 128, 1024, device=device).to(memory_format=memory_format)
            tile = 256 if variant == "tiled" else None
            if name == "bicubic":
                def apply(x):
                    return upsample_image(x, 2, "bicubic")
            else:
                net = build(name).eval()
                apply = prepare(net, "eager" if variant == "tiled" else variant, device, lr)

            def step():
                with torch.inference_mode():
                    upsample_wrapped(apply, lr, 2, tile_columns=tile)

            items = 1
        if cuda:
            torch.cuda.reset_peak_memory_stats()
        step()  # warm-up (and compilation)
        sync()
        start = time.perf_counter()
        for _ in range(args["iters"]):
            step()
        sync()
        seconds = (time.perf_counter() - start) / args["iters"] / items
        peak = torch.cuda.max_memory_allocated() / 2**20 if cuda else peak_rss_mb() - base_rss
        queue.put((seconds, peak, ""))
    except Exception as exc:  # a variant that cannot run here (e.g. no C++ compiler for compile)
        queue.put((float("nan"), float("nan"), f"{type(exc).__name__}: {str(exc)[:80]}"))


def run_isolated(kind: str, name: str, variant: str, args: dict) -> tuple[float, float, str]:
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=measure, args=(kind, name, variant, args, queue))
    proc.start()
    result = queue.get()
    proc.join()
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iters", type=int, default=3, help="timed iterations per measurement")
    parser.add_argument("--batch", type=int, default=8, help="training batch (HR crops)")
    parser.add_argument("--crop", type=int, nargs=2, default=(64, 256), help="HR crop h w")
    parser.add_argument("--threads", type=int, default=2, help="torch CPU threads")
    parser.add_argument("--no-compile", action="store_true", help="skip torch.compile variants")
    parser.add_argument("--device", default=None, help="cpu or cuda (default: cuda if present)")
    parser.add_argument("--nets", nargs="+", choices=NETS, default=list(NETS),
                        help="networks to measure (default all)")
    ns = parser.parse_args(argv)
    sys.stdout.reconfigure(line_buffering=True)  # rows appear as they are measured
    import torch

    device = ns.device or ("cuda" if torch.cuda.is_available() else "cpu")
    args = dict(iters=ns.iters, batch=ns.batch, crop=tuple(ns.crop), threads=ns.threads,
                device=device)
    variants = ["eager", "channels_last"] + ([] if ns.no_compile else ["compile"])
    print(f"device {device}, torch {torch.__version__}, {ns.threads} threads, "
          f"{ns.iters} timed iterations; peak memory = "
          f"{'CUDA max allocated' if device == 'cuda' else 'growth of peak RSS'}")

    print(f"\ntraining, batch {ns.batch} x {ns.crop[0]} x {ns.crop[1]} HR crops")
    print(f"{'model':8} {'variant':14} {'samples/s':>10} {'x ' + ns.nets[0] + ' eager':>13} "
          f"{'peak MiB':>9}")
    ref = None
    for name in ns.nets:
        for variant in variants:
            sec, peak, err = run_isolated("train", name, variant, args)
            ref = ref or (1 / sec if variant == "eager" else None)
            rate = 1 / sec
            note = f"  ({err})" if err else ""
            print(f"{name:8} {variant:14} {rate:10.2f} {rate / ref if ref else float('nan'):13.2f} "
                  f"{peak:9.0f}{note}")

    print("\ninference, one 128 x 1024 scan -> 256 x 2048 (azimuth wrap-around)")
    print(f"{'model':8} {'variant':14} {'ms/scan':>10} {'x bicubic':>10} {'peak MiB':>9}")
    base, _, _ = run_isolated("infer", "bicubic", "eager", args)
    print(f"{'bicubic':8} {'eager':14} {base * 1e3:10.1f} {1.0:10.1f}")
    eager = {}
    for name in ns.nets:
        for variant in [*variants, "tiled"]:
            sec, peak, err = run_isolated("infer", name, variant, args)
            note = f"  ({err})" if err else ""
            print(f"{name:8} {variant:14} {sec * 1e3:10.1f} {sec / base:10.1f} {peak:9.0f}{note}")
            if variant == "eager":
                eager[name] = sec
    if "edge" in eager and "carn32" in eager:
        print(f"\nEdgeSR vs CARN (32 features, eager, same run): {eager['edge'] * 1e3:.1f} vs "
              f"{eager['carn32'] * 1e3:.1f} ms per 128 x 1024 scan = "
              f"{eager['edge'] / eager['carn32']:.2f}x")
    print("\n'tiled' = eager in 256-column tiles with 24 columns of circular context per side.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
