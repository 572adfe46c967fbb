"""Does the downstream-aware objective make a colorizer's keypoints more repeatable?

The same small colorizer (generator phase only) is trained from the same seeds with and without
the objective on consecutive-frame colour pairs of one simulated sequence (posed by the
simulator's ground truth), then scored on held-out simulated sequences of other layouts and
noise (other seeds; by default a hall and a corridor): the judge's keypoint repeatability
(lidarenh.odometry.repeatability: 3 px, reprojection with range and ground-truth pose) of GFTT
and ORB keypoints (500 per frame) on the sampler's ``sig_c`` images, and the chroma L1 (Lab
units) against the pseudo-colour target. Prints one Markdown row per (model, seed, sequence).

    python eval/studies/colour_objective.py --out results/colour_objective
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import lightning as L
import numpy as np
import torch

from lidarenh.data.colour_pairs import ColourDataModule
from lidarenh.io.sources import open_recording
from lidarenh.nets.colorizer import Colorizer
from lidarenh.odometry.repeatability import sequence_repeatability
from lidarenh.preprocess.colour import pseudo_colour, resolve_spec
from lidarenh.sampling.enhance import ColorizerModel, Enhancer
from lidarenh.sampling.keypoints import make_detector
from lidarenh.sim import simulate_sequence
from lidarenh.training.colorize import ColorizeModule
from lidarenh.training.colour_metrics import chroma_l1

SENSOR = {"sensor": "os0-64", "columns": 512, "workers": 1}
DETECTORS = ("gftt", "orb")


def train(dm: ColourDataModule, seed: int, steps: int, **weights) -> tuple[ColorizeModule, float]:
    """A small colorizer, `steps` generator steps from `seed`; (module, seconds)."""
    L.seed_everything(seed, verbose=False)
    net = Colorizer(widths=[8, 16, 32, 32], blocks=[1, 1, 1, 1], stem=8)
    module = ColorizeModule(net, lr=1e-3, **weights)
    trainer = L.Trainer(max_steps=steps, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False,
                        limit_val_batches=0, num_sanity_val_steps=0, accelerator="cpu")
    start = time.perf_counter()
    trainer.fit(module, datamodule=dm)
    return module.eval(), time.perf_counter() - start


def repeatability(enhancer: Enhancer, kind: str, frames, poses) -> dict[str, float]:
    """Detector name -> the judge's repeatability of its keypoints on image `kind`."""
    return {name: sequence_repeatability(frames, poses, lambda f: enhancer(f, [kind]),
                                         make_detector(name, max_keypoints=500))[kind]
            for name in DETECTORS}


def scores(module: ColorizeModule, spec: str, frames, poses) -> dict[str, float]:
    """Repeatability per detector on sig_c, and the chroma L1 (Lab units) of held-out frames."""
    model = ColorizerModel(module.net, {}, "", spec=resolve_spec(spec))
    out = repeatability(Enhancer(colorizer=model), "sig_c", frames, poses)
    errors = []
    for f in frames:
        pc = pseudo_colour(f, spec)
        with torch.no_grad():
            pred = module.net(pc.net_input[None])
        errors.append(float(chroma_l1(pred, pc.chroma[None], pc.valid[None, None])))
    out["chroma_l1"] = float(np.mean(errors))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/colour_objective"))
    parser.add_argument("--train-scene", default="hall")
    parser.add_argument("--held", nargs="+", default=["hall:11", "corridor:12"],
                        help="held-out sequences, scene:seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--repeatability-weight", type=float, default=1.0)
    parser.add_argument("--descriptor-weight", type=float, default=0.5)
    parser.add_argument("--spec", default="lab")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    dm = ColourDataModule(
        simulate={"scene": args.train_scene, "scans": 10, "seed": 0, **SENSOR},
        store_dir=str(args.out / "train"), spec=args.spec, crop=(32, 256), batch_size=8,
        num_workers=0, pairs=True, val_fraction=0.0, crops_per_scan=8,
    )
    held = {}
    for item in args.held:
        scene, seed = item.split(":")
        out = args.out / item.replace(":", "-")  # simulated once, read again on a rerun
        rec = open_recording(out if out.exists() else simulate_sequence(
            scene, 8, out=out, seed=int(seed), **SENSOR))
        frames = [rec[i] for i in range(len(rec))]
        held[item] = frames, rec.ground_truth.at([f.stamp_ns for f in frames])
    weights = {"plain": {}, "objective": {"repeatability_weight": args.repeatability_weight,
                                          "descriptor_weight": args.descriptor_weight}}
    print("| model | seed | train s | held out | " + " | ".join(DETECTORS) + " | chroma L1 |")
    print("|---|---|---|---|" + "---|" * (len(DETECTORS) + 1))
    for item, (frames, poses) in held.items():  # the grey image the colorizer starts from
        s = repeatability(Enhancer(), "sig", frames, poses)
        print(f"| native sig | - | - | {item} | " + " | ".join(f"{s[d]:.3f}" for d in DETECTORS)
              + " | - |", flush=True)
    for name, w in weights.items():
        for seed in args.seeds:
            module, seconds = train(dm, seed, args.steps, **w)
            for item, (frames, poses) in held.items():
                s = scores(module, args.spec, frames, poses)
                cells = " | ".join(f"{s[d]:.3f}" for d in DETECTORS)
                print(f"| {name} | {seed} | {seconds:.0f} | {item} | {cells} | "
                      f"{s['chroma_l1']:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
