"""Time per frame of each stage of the keypoint pipeline against KISS-ICP on all points / voxels.

    python eval/bench_pipeline.py ../shared/data/ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap
    python eval/bench_pipeline.py /tmp/corridor --scans 30 --combo rng,sig --detector orb \
        [--sr ckpt_or_exported_folder ...] [--colorizer ckpt_or_exported_folder]
    python eval/bench_pipeline.py outputs/sim/corridor20 --preset realtime \
        --sr exported_fast_signal_sr [--colorizer exported_fast_colorizer]

Stages (ms per frame, one thread, for torch and onnxruntime alike): preprocess (gamma /
CLAHE of the native images), enhance (SR, colorization and the preprocessing of their outputs;
only with models), detect, match (MNN against the previous frame, per image kind), register
(KISS-ICP on the sampled points, its voxelization off). Baselines measured in the same run on
the same frames: KISS-ICP as shipped on all points (raw) and on the voxel sample (voxel).
Printed as ms and as ratios to each, by the wall clock and by this process's CPU clock (on a
shared machine the wall clock also counts the waits for other processes; the CPU clock is what
the work itself costs).

``--preset realtime`` measures, in one run on one thread, KISS-ICP raw, the voxel baseline,
rng_sig (native images, no model) and every built-in combination the given models can make;
it prints the stage table of rng_sig and of the fastest combination that uses a model, and
ends with the line ``realtime: comb_N enhance+detect+match+register X ms/frame, KISS-ICP raw
Y ms/frame, ratio X/Y`` (X includes the native preprocessing). ``--pyramid-levels N`` runs
ORB on N scale levels instead of OpenCV's 8 (the price in accuracy of 2:
docs/reports/2026-12-24-sensor-rate.md).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from lidarenh.errors import LidarEnhError
from lidarenh.odometry.kiss import run_kiss_icp
from lidarenh.sampling.combos import IMAGE_KINDS, Combination, paper_combos

STAGES = ("preprocess", "enhance", "detect", "match", "register")
NATIVE = ("rng", "sig")
REALTIME_MS = 100.0  # a 10 Hz sensor's frame period
REALTIME_RATIO = 1.5  # the most a model comb may cost against KISS-ICP on every point


def parse(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording")
    parser.add_argument("--scans", type=int, default=20)
    parser.add_argument("--combo", default="rng,sig", help="image kinds, comma-separated")
    parser.add_argument("--preset", choices=("realtime",), default=None,
                        help="realtime: rng_sig and every model combo, fastest one reported")
    parser.add_argument("--detector", default="orb")
    parser.add_argument("--max-keypoints", type=int, default=500)
    parser.add_argument("--pyramid-levels", type=int, default=None,
                        help="ORB scale levels (default OpenCV's 8; 2 cuts ORB's cost)")
    parser.add_argument("--weights", default=None)
    parser.add_argument("--sr", nargs="*", default=[])
    parser.add_argument("--colorizer", default=None)
    parser.add_argument("--signal-channel", default="signal")
    return parser.parse_args(argv)


def load(args):
    """(frames, enhancer, detector, combos to measure); LidarEnhError for bad input."""
    from lidarenh.io.sources import open_recording
    from lidarenh.odometry.pipeline import ModelSpec, SamplingSettings, build_enhancer
    from lidarenh.sampling.keypoints import make_detector

    rec = open_recording(args.recording)
    sampling = SamplingSettings(
        args.detector, args.max_keypoints, args.weights, signal_channel=args.signal_channel
    )
    enhancer = build_enhancer(ModelSpec("bench", args.sr, args.colorizer), sampling, threads=1)
    detector = make_detector(args.detector, max_keypoints=args.max_keypoints, weights=args.weights,
                             pyramid_levels=args.pyramid_levels)
    frames = [rec[i] for i in range(min(len(rec), args.scans))]
    can = enhancer.available(frames[0])
    if args.preset == "realtime":
        combos = [c for c in paper_combos() if set(c.images) <= can
                  and (c.name == "rng_sig" or c.needs_sr or c.needs_colour)]
        if not any(c.needs_sr or c.needs_colour for c in combos):
            raise LidarEnhError(
                f"{args.recording}: --preset realtime expected models (--sr / --colorizer) that "
                f"make a combination's images, found images {sorted(can)} only"
            )
        return frames, enhancer, detector, combos
    combo = Combination("bench", tuple(args.combo.split(",")))
    missing = set(combo.images) - can
    if missing:
        raise LidarEnhError(
            f"{args.recording}: combo {args.combo} needs {sorted(missing)}, "
            "which this recording / these models cannot make"
        )
    return frames, enhancer, detector, [combo]


def image_pass(frames, enhancer, detector, kinds):
    """Make, detect and track every image kind of every frame once.

    Returns per frame a dict: ``seconds`` (image kind -> (wall, CPU) seconds to make it, from
    Enhancer.seconds / cpu_seconds), ``detect`` / ``match`` (kind -> (wall, CPU) seconds) and
    ``points`` (kind -> point indices kept).
    """
    from lidarenh.sampling.matching import match_features
    from lidarenh.sampling.sampler import native_pixels, pixel_point_indices

    enhancer(frames[0], kinds)  # warm-up: first-call allocations are not a frame's cost
    prev, out = {}, []
    for frame in frames:
        images = enhancer(frame, kinds)
        timing = {"seconds": {k: (v, enhancer.cpu_seconds[k]) for k, v in
                              enhancer.seconds.items()}, "detect": {}, "match": {}, "points": {}}
        for kind in kinds:
            t0 = clocks()
            feats = detector({"image": images[kind]})
            t1 = clocks()
            if kind in prev:
                kp = feats["keypoints"][match_features(prev[kind], feats)[:, 1]]
            else:
                kp = feats["keypoints"]
            timing["detect"][kind] = since(t0, t1)
            timing["match"][kind] = since(t1)
            prev[kind] = feats
            rows, cols = native_pixels(kp, images[kind].shape[:2], frame.shape)
            timing["points"][kind] = pixel_point_indices(frame, rows, cols)
        out.append(timing)
    return out


def images_needed(kinds) -> set[str]:
    """`kinds` and the grey images they are made from (sig_2r_c -> sig_2r, sig_c -> sig)."""
    bases = {("rng" if IMAGE_KINDS[k][0] == "range" else "sig") + ("_2r" if IMAGE_KINDS[k][1]
                                                                    else "") for k in kinds}
    return set(kinds) | bases


def clocks() -> np.ndarray:
    """(wall, this process's CPU) seconds now: on a shared machine the CPU clock is what the
    work costs without its waits for other processes."""
    return np.array([time.perf_counter(), time.process_time()])


def since(start: np.ndarray, end: np.ndarray | None = None) -> np.ndarray:
    """(wall, CPU) seconds from `start` to `end` (default: now)."""
    return (clocks() if end is None else end) - start


def combo_stages(frames, timings, combo, odo) -> tuple[dict, float]:
    """(stage -> (wall, CPU) ms/frame with "total", mean sampled points per frame) of one
    combination: each image it needs counted once, native ones as preprocess, the rest as
    enhance."""
    from lidarenh.sampling.sampler import points_of

    stage = {k: np.zeros(2) for k in STAGES[:-1]}
    clouds = []
    need = images_needed(combo.images)
    for frame, timing in zip(frames, timings, strict=True):
        seconds = timing["seconds"]
        stage["preprocess"] += sum((np.array(seconds[k]) for k in need if k in NATIVE), 0.0)
        stage["enhance"] += sum((np.array(seconds[k]) for k in need if k not in NATIVE), 0.0)
        stage["detect"] += sum(timing["detect"][k] for k in combo.images)
        stage["match"] += sum(timing["match"][k] for k in combo.images)
        idx = np.unique(np.concatenate([timing["points"][k] for k in combo.images]))
        clouds.append(points_of(frame, idx))
    ms = {k: 1e3 * v / len(frames) for k, v in stage.items()}
    ms["register"] = kiss_ms(clouds, odo, downsample=False)
    ms["total"] = sum(ms.values())
    return ms, float(np.mean([len(c[0]) for c in clouds]))


def baselines(frames, odo) -> tuple[dict, dict]:
    """({"raw", "voxel"} -> KISS-ICP ms/frame, the same -> mean points per frame)."""
    from lidarenh.odometry.pipeline import voxel_sample
    from lidarenh.sampling.sampler import points_of

    raw, voxel = [], []
    for frame in frames:
        xyz, t = points_of(frame, np.unique(frame.point_index[frame.point_index >= 0]))
        raw.append((xyz, t))
        keep = voxel_sample(xyz, odo.voxel)
        voxel.append((xyz[keep], t[keep]))
    ms = {"raw": kiss_ms(raw, odo, downsample=True), "voxel": kiss_ms(voxel, odo, False)}
    count = {"raw": np.mean([len(c[0]) for c in raw]), "voxel": np.mean([len(c[0]) for c in voxel])}
    return ms, count


def kiss_ms(clouds, odo, downsample: bool) -> np.ndarray:
    """KISS-ICP over `clouds` (one thread, as `odo` says), (wall, CPU) ms per frame."""
    t = clocks()
    run_kiss_icp(clouds, max_range=odo.max_range, voxel_size=odo.voxel, downsample=downsample,
                 threads=odo.threads)
    return 1e3 * since(t) / len(clouds)


def print_table(name: str, ms: dict, base: dict) -> None:
    """Stage table: wall ms, CPU ms, and each as a ratio to KISS-ICP raw / voxel."""
    raw, voxel = base["raw"], base["voxel"]
    print(f"\n{name}:")
    print(f"| stage | ms/frame | CPU ms/frame | / KISS-ICP raw ({raw[0]:.1f} ms, CPU "
          f"{raw[1]:.1f}) | CPU / raw CPU | / KISS-ICP voxel ({voxel[0]:.1f} ms) |")
    print("|---|---|---|---|---|---|")
    rows = {**ms, "KISS-ICP raw (as shipped)": raw, "KISS-ICP voxel sample": voxel}
    for key, (wall, cpu) in rows.items():
        print(f"| {key} | {wall:.2f} | {cpu:.2f} | {wall / raw[0]:.3f} | {cpu / raw[1]:.3f} "
              f"| {wall / voxel[0]:.3f} |")


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    import cv2
    import torch

    from lidarenh.odometry.pipeline import OdometrySettings

    torch.set_num_threads(1)
    cv2.setNumThreads(1)  # OpenCV's CLAHE, resize and ORB too: one thread, as the target says
    try:
        frames, enhancer, detector, combos = load(args)
    except LidarEnhError as exc:
        print(f"bench_pipeline: error: {exc}", file=sys.stderr)
        return 2
    odo = OdometrySettings(threads=1)
    kinds = sorted({k for c in combos for k in c.images})
    timings = image_pass(frames, enhancer, detector, kinds)
    base_ms, count = baselines(frames, odo)
    results = {c.name: combo_stages(frames, timings, c, odo) for c in combos}
    h, w = frames[0].shape
    levels = f" ({args.pyramid_levels} pyramid levels)" if args.pyramid_levels else ""
    print(f"{args.recording}: {len(frames)} frames {h}x{w}, detector {args.detector}{levels}, "
          "one thread; points/frame: raw {raw:.0f}, voxel {voxel:.0f}".format(**count))
    for c in combos:
        ms, points = results[c.name]
        print(f"  {c.name} ({','.join(c.images)}): total {ms['total'][0]:.1f} ms/frame "
              f"(CPU {ms['total'][1]:.1f}), {points:.0f} points/frame, ratio to KISS-ICP raw "
              f"{ms['total'][0] / base_ms['raw'][0]:.2f}")
    if args.preset != "realtime":
        print_table(f"combo {args.combo}", results[combos[0].name][0], base_ms)
        return 0
    report_realtime(combos, {name: ms for name, (ms, _) in results.items()}, base_ms)
    return 0


def report_realtime(combos, results: dict, base: dict) -> None:
    """Tables of rng_sig and the fastest (wall clock) model combo, the target, the closing
    ``realtime:`` line (wall clock, as the target is stated) and its CPU-clock twin."""
    with_models = [c for c in combos if c.needs_sr or c.needs_colour]
    fastest = min(with_models, key=lambda c: results[c.name]["total"][0])
    print_table("rng_sig (no model)", results["rng_sig"], base)
    print_table(f"{fastest.name} (fastest with models)", results[fastest.name], base)
    (total, total_cpu), (raw, raw_cpu) = results[fastest.name]["total"], base["raw"]
    met = total <= REALTIME_MS and total / raw <= REALTIME_RATIO
    met_cpu = total_cpu <= REALTIME_MS and total_cpu / raw_cpu <= REALTIME_RATIO
    print(f"\ntarget (<= {REALTIME_MS:.0f} ms/frame and <= {REALTIME_RATIO}x KISS-ICP raw): "
          f"{'met' if met else 'NOT met'} (wall clock), {'met' if met_cpu else 'NOT met'} (CPU)")
    print(f"realtime (CPU time): {fastest.name} {total_cpu:.1f} ms/frame, KISS-ICP raw "
          f"{raw_cpu:.1f} ms/frame, ratio {total_cpu / raw_cpu:.2f}")
    print(f"realtime: {fastest.name} enhance+detect+match+register {total:.1f} ms/frame, "
          f"KISS-ICP raw {raw:.1f} ms/frame, ratio {total / raw:.2f}")


if __name__ == "__main__":
    sys.exit(main())
