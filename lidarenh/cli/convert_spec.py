"""`lidarenh convert-spec SOURCE OUT`: a colorizer of an older colour spec, at the current one.

SOURCE is a colorization checkpoint (``.ckpt``) or an exported card (``model.json``, or the
folder that holds it); OUT is where the converted file goes (OUT = SOURCE rewrites it in place).
Only the spec (and a ``rank_input`` colorizer's network arguments) change: the weights, the
graph and every other fact are kept, and the model gives the outputs it gave
(:mod:`lidarenh.preprocess.colour_convert`). A spec the current version cannot express is one
sentence naming the file and its version, and nothing is written.

Loading an older checkpoint or card converts it in memory anyway, with a one-line warning;
this command makes the conversion once, so the file loads without it.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from lidarenh.errors import fail
from lidarenh.preprocess.colour_convert import CURRENT_VERSION, convert_record


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", help="a colorize .ckpt, or an exported model.json / folder")
    parser.add_argument("out", help="the converted file (the same path: rewrite in place)")


def run(args: argparse.Namespace) -> int:
    source, out = Path(args.source), Path(args.out)
    if source.is_dir():
        source = source / "model.json"
    if source.suffix == ".json":
        version = convert_card(source, out)
    else:
        version = convert_checkpoint(source, out)
    if version is None:
        print(f"{source}: already colour spec version {CURRENT_VERSION}; nothing written")
    else:
        print(f"{source}: colour spec version {version} -> {CURRENT_VERSION}, wrote {out}")
    return 0


def convert_checkpoint(source: Path, out: Path) -> int | None:
    """Write `source` (a colorize checkpoint) at the current spec to `out`; the old version,
    None when it was current (nothing written)."""
    import torch  # deferred: `lidarenh --help` does not load it

    from lidarenh.checkpoint import read_checkpoint
    from lidarenh.preprocess.colour import ColourSpec, describe_spec

    ckpt = read_checkpoint(source)
    info = ckpt.get("lidarenh")
    if not isinstance(info, dict) or info.get("kind") != "colorize":
        kind = info.get("kind") if isinstance(info, dict) else None
        raise fail(source, "a colorization checkpoint",
                   f"a {kind!r} checkpoint" if kind else "a file without lidarenh metadata")
    new, version = convert_record(info, str(source))
    if version is None:
        return None
    try:
        spec = ColourSpec(**new["spec"])
    except ValueError as exc:
        raise fail(source, "a valid colour spec", str(exc)) from None
    new["spec_doc"] = describe_spec(spec)  # the sentence of the current version
    new["spec_converted_from"] = version
    _replace(out, lambda tmp: torch.save({**ckpt, "lidarenh": new}, tmp))
    return version


def convert_card(source: Path, out: Path) -> int | None:
    """Write `source` (an exported model.json) at the current spec to `out`; as above."""
    try:
        card = json.loads(source.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise fail(source, "an exported model card (JSON)", f"an unreadable file ({exc})") from None
    if not isinstance(card, dict) or card.get("kind") != "colorize":
        kind = card.get("kind") if isinstance(card, dict) else None
        raise fail(source, "the card of an exported colorizer",
                   f"the card of a {kind!r} model" if kind else "another JSON file")
    new, version = convert_record(card, str(source), "colour_spec")
    if version is None:
        return None
    new["colour_spec_converted_from"] = version
    _replace(out, lambda tmp: tmp.write_text(json.dumps(new, indent=2) + "\n"))
    return version


def _replace(out: Path, write) -> None:
    """Write through `write(tmp)` beside `out`, then rename it into place (a killed run
    leaves `out` as it was)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
