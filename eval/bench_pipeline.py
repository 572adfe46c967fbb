"""Time per frame of each stage of the keypoint pipeline against KISS-ICP on all points / voxels.

    python eval/bench_pipeline.py ../shared/data/ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap
    python eval/bench_pipeline.py /tmp/corridor --scans 30 --combo rng,sig --detector orb \
        [--sr ckpt_or_exported_folder ...] [--colorizer ckpt_or_exported_folder]

Stages (ms per frame, one thread, for torch and onnxruntime alike): preprocess (gamma /
CLAHE), enhance (SR, colorization; only with models), detect, match (MNN), register (KISS-ICP
on the sampled points, its voxelization off). Baselines measured in the same run on the same
frames: KISS-ICP as shipped on all points (raw) and on the voxel sample (voxel). Printed as ms
and as ratios to each.
"""

from __future__ import annotations

import argparse
import sys
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording")
    parser.add_argument("--scans", type=int, default=20)
    parser.add_argument("--combo", default="rng,sig", help="image kinds, comma-separated")
    parser.add_argument("--detector", default="orb")
    parser.add_argument("--max-keypoints", type=int, default=500)
    parser.add_argument("--weights", default=None)
    parser.add_argument("--sr", nargs="*", default=[])
    parser.add_argument("--colorizer", default=None)
    parser.add_argument("--signal-channel", default="signal")
    args = parser.parse_args(argv)

    import numpy as np
    import torch

    from lidarenh.errors import LidarEnhError
    from lidarenh.io.sources import open_recording
    from lidarenh.odometry.kiss import run_kiss_icp
    from lidarenh.odometry.pipeline import (
        ModelSpec,
        OdometrySettings,
        SamplingSettings,
        build_enhancer,
        voxel_sample,
    )
    from lidarenh.sampling.combos import Combination
    from lidarenh.sampling.keypoints import make_detector
    from lidarenh.sampling.matching import match_features
    from lidarenh.sampling.sampler import native_pixels, pixel_point_indices, points_of

    torch.set_num_threads(1)
    try:
        rec = open_recording(args.recording)
        combo = Combination("bench", tuple(args.combo.split(",")))
        sampling = SamplingSettings(
            args.detector, args.max_keypoints, args.weights, signal_channel=args.signal_channel
        )
        enhancer = build_enhancer(ModelSpec("bench", args.sr, args.colorizer), sampling, threads=1)
        detector = make_detector(
            args.detector, max_keypoints=args.max_keypoints, weights=args.weights
        )
        n = min(len(rec), args.scans)
        frames = [rec[i] for i in range(n)]
        missing = set(combo.images) - enhancer.available(frames[0])
        if missing:
            raise LidarEnhError(
                f"{args.recording}: combo {args.combo} needs {sorted(missing)}, "
                "which this recording / these models cannot make"
            )
    except LidarEnhError as exc:
        print(f"bench_pipeline: error: {exc}", file=sys.stderr)
        return 2
    odo = OdometrySettings()
    stage = dict.fromkeys(("preprocess", "enhance", "detect", "match"), 0.0)
    sampled, raw, voxel, prev = [], [], [], {}
    for frame in frames:
        t0 = time.perf_counter()
        base = enhancer(frame, [k for k in combo.images if k in ("rng", "sig")])
        t1 = time.perf_counter()
        if set(combo.images) <= set(base):
            images, t2 = base, t1
        else:  # the enhancer recomputes the base images: count only what comes on top
            images = enhancer(frame, combo.images)
            t2 = time.perf_counter() - (t1 - t0)
        stage["preprocess"] += t1 - t0
        stage["enhance"] += max(t2 - t1, 0.0)
        idx = []
        for kind in combo.images:
            t3 = time.perf_counter()
            feats = detector({"image": images[kind]})
            t4 = time.perf_counter()
            if kind in prev:
                pairs = match_features(prev[kind], feats)
                kp = feats["keypoints"][pairs[:, 1]]
            else:
                kp = feats["keypoints"]
            t5 = time.perf_counter()
            stage["detect"] += t4 - t3
            stage["match"] += t5 - t4
            prev[kind] = feats
            rows, cols = native_pixels(kp, images[kind].shape[:2], frame.shape)
            idx.append(pixel_point_indices(frame, rows, cols))
        sampled.append(points_of(frame, np.unique(np.concatenate(idx))))
        all_idx = np.unique(frame.point_index[frame.point_index >= 0])
        xyz, t = points_of(frame, all_idx)
        raw.append((xyz, t))
        keep = voxel_sample(xyz, odo.voxel)
        voxel.append((xyz[keep], t[keep]))

    def kiss_ms(clouds, downsample):
        t = time.perf_counter()
        run_kiss_icp(clouds, max_range=odo.max_range, voxel_size=odo.voxel, downsample=downsample,
                     threads=odo.threads)
        return 1e3 * (time.perf_counter() - t) / len(clouds)

    register = kiss_ms(sampled, False)
    raw_ms, voxel_ms = kiss_ms(raw, True), kiss_ms(voxel, False)
    ms = {k: 1e3 * v / n for k, v in stage.items()} | {"register": register}
    ms["total"] = sum(ms.values())
    count = {
        name: np.mean([len(c[0]) for c in clouds])
        for name, clouds in (("sampled", sampled), ("voxel", voxel), ("raw", raw))
    }
    print(
        f"{args.recording}: {n} frames, combo {args.combo}, detector {args.detector}; "
        "points/frame: " + ", ".join(f"{k} {v:.0f}" for k, v in count.items())
    )
    print(
        f"| stage | ms/frame | / KISS-ICP raw ({raw_ms:.1f} ms) "
        f"| / KISS-ICP voxel ({voxel_ms:.1f} ms) |"
    )
    print("|---|---|---|---|")
    for key, value in ms.items():
        print(f"| {key} | {value:.2f} | {value / raw_ms:.3f} | {value / voxel_ms:.3f} |")
    print(f"| KISS-ICP raw (as shipped) | {raw_ms:.2f} | 1.000 | {raw_ms / voxel_ms:.3f} |")
    print(f"| KISS-ICP voxel sample | {voxel_ms:.2f} | {voxel_ms / raw_ms:.3f} | 1.000 |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
