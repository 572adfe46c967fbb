"""`lidarenh colorize CKPT INPUT --out DIR`: colour images of lidar scans or SR outputs.

INPUT is a recording (anything open_recording reads), or SR outputs of ``lidarenh upsample``:
one ``.npy`` file or a folder of them, float32 images of the luminance channel in sensor units
(0 = no return). The luminance is made exactly as in training (the checkpoint's colour spec:
the paper's CLAHE below p_thresh + gamma on signal, or on the fallback channel, reflectivity,
for recordings without signal); the network predicts its chroma and

- ``<stem>_<scan>_colour.png``: 8-bit sRGB colour image (H x W; black = no return);
- with ``--side-by-side``: ``<stem>_<scan>_panel.png``: input | prediction | target (the
  pseudo-colour target when the recording has near-IR and reflectivity, else input | prediction);

plus ``colorize.json`` naming the checkpoint, spec and files. The ``--out`` folder is built
beside its name and swapped in when complete, replacing an earlier colorize output there (a
folder of other files is refused); a killed run leaves the previous output as it was.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from lidarenh.errors import ConfigError, fail
from lidarenh.io.atomic import AtomicOutput, check_replaceable
from lidarenh.io.sources import open_recording
from lidarenh.preprocess.colour_input import needs_range, network_input

MANIFEST = "colorize.json"  # marks a folder as a colorize output, which a rerun may replace


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", help="a colorization checkpoint (.ckpt) of train/colorize.py")
    parser.add_argument("input", help="a recording, or an SR output .npy / folder of .npy")
    parser.add_argument("--out", required=True,
                        help="output folder (created; replaced whole when it holds an earlier "
                             "colorize.json)")
    parser.add_argument("--scan", type=int, default=None, help="only this scan (0-based)")
    parser.add_argument("--side-by-side", action="store_true",
                        help="also write input | prediction | target panels")
    parser.add_argument("--topic", default=None, help="point-cloud topic of a bag")
    parser.add_argument("--metadata", default=None, help="sensor metadata JSON")


def _images(args) -> list[tuple[str, dict]]:
    """(name, channels mapping) per scan or .npy image, in order."""
    import numpy as np

    path = Path(args.input)
    npys = sorted(path.glob("*.npy")) if path.is_dir() else [path] if path.suffix == ".npy" else []
    if npys:
        out = []
        for f in npys:
            try:
                image = np.load(f, allow_pickle=False)
            except (ValueError, OSError) as exc:
                raise fail(f, "a .npy image", f"an unreadable file ({exc})") from None
            if image.ndim != 2 or image.dtype.kind not in "fiu":
                raise fail(f, "a 2-D numeric image (H, W)", f"{image.dtype} {image.shape}")
            out.append((f.stem, {"luminance": image.astype(np.float32), "source": str(f)}))
        return out
    recording = open_recording(path, topic=args.topic, metadata=args.metadata)
    if args.scan is not None and not 0 <= args.scan < len(recording):
        raise ConfigError(
            f"{args.input}: expected a scan number in 0..{len(recording) - 1}, found {args.scan}"
        )
    scans = range(len(recording)) if args.scan is None else [args.scan]
    stem = path.name.split(".")[0]
    return [(f"{stem}_{i:05d}", {"frame": recording[i]}) for i in scans]


def run(args: argparse.Namespace) -> int:
    from lidarenh.checkpoint import checkpoint_spec, load_checkpoint  # deferred: torch

    net, info, _ = load_checkpoint(args.checkpoint, expected_kind="colorize")
    spec = checkpoint_spec(info, args.checkpoint)
    images = _images(args)  # the input is checked before the output folder is made
    out = Path(args.out)
    check_replaceable(out, MANIFEST, "colorize output")
    # the whole --out folder is built beside it and swapped in when complete: a killed run
    # leaves the previous output as it was (lidarenh.io.atomic)
    with AtomicOutput(out, overwrite=True, what="colorize output") as staged:
        staged.mkdir()
        written = []
        for name, item in images:
            written.extend(colour_image(net, spec, name, item, staged, args.side_by_side))
        (staged / MANIFEST).write_text(json.dumps({
            "checkpoint": str(Path(args.checkpoint).resolve()),
            "input": str(Path(args.input).resolve()),
            "spec": info.get("spec"),
            "files": written,
        }, indent=2))
    print(f"wrote {len(written)} colour image(s) to {out}")
    return 0


def colour_image(net, spec, name: str, item: dict, out: Path, side_by_side: bool) -> list[str]:
    """Colorize one scan or image (an item of :func:`_images`) into folder `out`.

    Writes ``<name>_colour.png`` (8-bit sRGB, H x W, black = no return) and with
    `side_by_side` ``<name>_panel.png``; returns their file names.
    """
    import numpy as np

    # deferred: torch and kornia load when a checkpoint runs, not for --help
    import torch

    from lidarenh.preprocess.colour import compose_rgb, luminance_image, pseudo_colour
    from lidarenh.training.colour_metrics import colour_panel

    target = None
    if "frame" in item:
        frame = item["frame"]
        lum_name = spec.luminance if getattr(frame, spec.luminance) is not None \
            else spec.fallback_luminance
        if lum_name is None or getattr(frame, lum_name) is None:
            frame.channel(spec.luminance)  # raises: names the file and the channels it has
        valid = frame.valid
        # L as the checkpoint's spec makes it (paper preprocessing or auto-exposure)
        lum = luminance_image(frame.channel(lum_name), valid, spec)
        seen = network_input(spec, lum_name, frame.channel(lum_name), frame.range, valid, lum)
        if frame.near_ir is not None and frame.reflectivity is not None:
            target = pseudo_colour(frame, spec)
    else:
        image = item["luminance"]
        if needs_range(spec):
            raise fail(name, "a scan with range (this checkpoint's network sees range-"
                       "corrected signal ranks)", "an image without range")
        valid = image > 0
        lum = luminance_image(image, valid, spec)
        seen = network_input(spec, "", image, None, valid, lum)  # L or its ranks
    x = torch.from_numpy(np.asarray(lum, dtype=np.float32))[None, None]  # (1, 1, H, W)
    mask = torch.from_numpy(valid)[None, None]
    with torch.inference_mode():
        chroma = net(torch.from_numpy(np.asarray(seen, dtype=np.float32))[None, None])
    rgb = (compose_rgb(x, chroma) * mask)[0]  # (3, H, W)
    _write_rgb(out / f"{name}_colour.png", rgb)
    files = [f"{name}_colour.png"]
    if side_by_side:
        truth = target.chroma[None] if target is not None else None
        panel = colour_panel(x, chroma, truth if truth is not None else chroma, mask)
        if truth is None:
            panel = panel[..., : 2 * x.shape[-1]]  # input | prediction only
        _write_rgb(out / f"{name}_panel.png", panel)
        files.append(f"{name}_panel.png")
    return files


def _write_rgb(path: Path, rgb) -> None:
    """(3, H, W) float sRGB in [0, 1] -> 8-bit PNG."""
    import cv2
    import numpy as np

    data = np.rint(rgb.clamp(0, 1).permute(1, 2, 0).numpy() * 255).astype(np.uint8)
    if not cv2.imwrite(str(path), cv2.cvtColor(data, cv2.COLOR_RGB2BGR)):
        raise fail(path, "a writable PNG path", "a write error")
