"""Which scans a folder of clouds holds: those asked for, less those whose files do not read.

A file that cannot be whole by its size and header (empty, truncated) is left out when the
folder opens (:func:`readable_scans`); one whose damage shows only when it is decoded (a
corrupt LZF block of a compressed PCD, a bad line of an ascii PCD or PLY: :func:`hidden_damage`
says which files can have it) is left out when a reader first meets it: iterating the
recording, preparing a training store (:func:`lidarenh.io.recording.read_or_skip`), opening
it for the judge or ``lidarenh info`` (``CloudFolderRecording.drop_unreadable``). Each such
scan gets one warning naming its file and the reason and is listed in ``rec.skipped``;
``lidarenh info`` counts them. A recording where no scan reads is an error."""

from __future__ import annotations

from pathlib import Path

from lidarenh.errors import ConfigError, fail, warn
from lidarenh.io.clouds.files import cloud_problem

HEAD_BYTES = 4096  # a PCD or PLY header is shorter


def scan_selection(value: object, count: int, path: Path, name: str) -> list[int]:
    """Scan numbers (0-based, into the folder's sorted files) from `value`: None = all,
    ``"a-b"`` (inclusive) or ``"a:b"`` (a slice), an int, a range or a list of ints."""
    if value is None:
        return list(range(count))
    try:
        if isinstance(value, str):
            text = value.replace(" ", "")
            if ":" in text:
                parts = [int(t) if t else None for t in text.split(":")]
                picks = list(range(count))[slice(*parts)]
            else:
                first, _, last = text.partition("-")
                picks = list(range(int(first), int(last or first) + 1))
        elif isinstance(value, int):
            picks = [value]
        else:
            picks = [int(v) for v in value]
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: expected {name} as scans 'a-b', 'a:b' or a list of scan "
                          f"numbers, found {value!r}") from None
    if not picks or min(picks) < 0 or max(picks) >= count:
        raise ConfigError(f"{path}: expected {name} within scans 0-{count - 1}, found "
                          f"{value!r}")
    return sorted(set(picks))


def readable_scans(path: Path, files: list[Path]) -> tuple[set[int], list[tuple[Path, str]]]:
    """(scans whose files look whole, (file, why) of the others): a warning for each file
    left out (:func:`lidarenh.io.clouds.files.cloud_problem`); none readable is an error."""
    readable, skipped = set(), []
    for i, file in enumerate(files):
        problem = cloud_problem(file)
        if problem is None:
            readable.add(i)
        else:
            skipped.append((file, problem))
            warn(f"{file}: scan skipped ({problem})")
    if not readable:
        raise fail(path, "at least one readable point cloud file",
                   f"{len(files)} unreadable ones ({skipped[0][0].name}: {skipped[0][1]})")
    return readable, skipped


def hidden_damage(path: Path) -> bool:
    """Whether damage to the cloud file at `path` can hide from its size and header (only
    decoding finds it): a binary_compressed or ascii PCD, an ascii PLY. Binary PCDs and PLYs
    and KITTI .bin files are whole when their size is (:func:`cloud_problem`)."""
    suffix = path.suffix.lower()
    if suffix not in (".pcd", ".ply"):
        return False
    try:
        with path.open("rb") as file:
            head = file.read(HEAD_BYTES).lower()
    except OSError:
        return True
    if suffix == ".pcd":
        data = head.partition(b"\ndata ")[2].split(b"\n", 1)[0].strip()
        return data != b"binary"
    return b"format ascii" in head

