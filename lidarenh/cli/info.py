"""`lidarenh info PATH`: what a recording holds, in a few lines a person can read.

Sensor, image size, scans, channels present and absent, stagger, ground truth (poses and time
span) and the bag's topics; ``--json`` prints the reader's full ``describe()`` instead.
"""

from __future__ import annotations

import argparse
import json

from lidarenh.io.sources import open_recording

LABEL_WIDTH = 14
# describe() keys some readers add (cloud folders: how rows were found, points kept, stamps)
EXTRA_FACTS = (("rows_from", "rows from"), ("points_kept", "points kept"),
               ("ring_check", "ring check"), ("skipped", "skipped"),
               ("scan_rate", "scan rate"), ("stamps", "stamps"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", help="bag, ROS2 bag folder, .pcap/.osf, or folder of clouds")
    add_source_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print describe() as JSON")


def add_source_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by the commands that open one recording (info, view)."""
    parser.add_argument("--topic", default=None, help="bag: the PointCloud2 topic to read")
    parser.add_argument("--layout", default=None, choices=("ouster-ros", "tiers", "unorganized"),
                        help="bag: the driver layout (default: found from the data)")
    parser.add_argument("--metadata", default=None, help="Ouster sensor metadata JSON")
    parser.add_argument("--ground-truth", default=None,
                        help="side file of poses (TUM, KITTI, TIERS csv) or pose folder")
    parser.add_argument("--beams", type=int, default=None,
                        help="unorganized clouds: the sensor's ring count (default: estimated)")
    parser.add_argument("--sensor", default=None,
                        help="unorganized clouds: the sensor model (OS0-64, HDL-64E, VLP-16, "
                             "Pandar64, ...), which says the ring count")


def open_from_args(args: argparse.Namespace):
    """The recording named by the shared source arguments."""
    return open_recording(args.path, topic=args.topic, layout=args.layout,
                          metadata=args.metadata, ground_truth=args.ground_truth,
                          beams=args.beams, sensor=args.sensor)


def run(args: argparse.Namespace) -> int:
    rec = open_from_args(args)
    facts = rec.describe()
    if args.json:
        print(json.dumps(facts, indent=2, default=str))
        return 0
    for label, value in summary(rec, facts):
        print(f"{label + ':' if label else '':<{LABEL_WIDTH}} {value}")
    return 0


def summary(rec, facts: dict) -> list[tuple[str, str]]:
    """(label, text) lines for a recording and its describe() facts."""
    geo = rec.geometry
    present = facts.get("channels_present") or []
    absent = facts.get("channels_absent") or []
    lines = [
        ("path", str(rec.path)),
        ("format", _format_line(facts)),
        ("sensor", f"{facts.get('sensor') or geo.model}"),
        ("geometry", str(facts.get("geometry") or geo.source or "unknown")),
        ("image", f"{geo.H} x {geo.W} (rows x columns), {geo.frequency_hz:g} Hz"),
        ("scans", str(len(rec))),
        ("channels", f"present {', '.join(present) or 'none'}; "
                     f"absent {', '.join(absent) or 'none'}"),
        ("stagger", str(facts.get("stagger", "unknown"))),
        *[(label, str(facts[key])) for key, label in EXTRA_FACTS if facts.get(key)],
        ("ground truth", _truth_line(rec, facts)),
    ]
    topics = facts.get("topics")
    if topics:
        lines.append(("topics", f"{len(topics)}"))
        lines += [("", f"{name}: {kind}") for name, kind in topics.items()]
    for note in facts.get("notes") or []:
        lines.append(("note", str(note)))
    return lines


def _format_line(facts: dict) -> str:
    parts = [str(facts.get("format", "unknown"))]
    for key in ("layout", "topic"):
        if facts.get(key):
            parts.append(f"{key} {facts[key]}")
    return ", ".join(parts)


def _truth_line(rec, facts: dict) -> str:
    truth = rec.ground_truth
    if truth is None:
        return "none"
    span = (truth.stamps_ns[-1] - truth.stamps_ns[0]) * 1e-9 if len(truth) else 0.0
    step = truth.positions[-1] - truth.positions[0] if len(truth) else [0, 0, 0]
    moved = float(sum(v * v for v in step) ** 0.5)
    source = truth.frame or str(facts.get("ground_truth", ""))
    return f"{len(truth)} poses over {span:.2f} s, {moved:.2f} m end to end ({source})"
