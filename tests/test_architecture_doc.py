"""docs/architecture.md stays true: every file it names exists, and README links it."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "architecture.md"
TOP = ("tests/", "train/", "eval/", "configs/", "docs/")


def named_files(text: str) -> set[str]:
    """Every ``something.py`` path the page names (inside backticks or table cells)."""
    return set(re.findall(r"(?<![\w/.])((?:[\w]+/)*[\w]+\.py)\b", text))


def exists(name: str) -> bool:
    if name.startswith(TOP):
        return (ROOT / name).exists()
    if "/" in name:  # paths below the package
        return (ROOT / "lidarenh" / name).exists()
    return any((ROOT / "lidarenh").rglob(name))  # a file named beside its folder's others


def test_every_file_the_map_names_exists():
    names = named_files(DOC.read_text())
    assert {"io/bags/read.py", "io/clouds/to_frame.py", "sampling/sampler.py"} <= names
    missing = sorted(n for n in names if not exists(n))
    assert not missing, f"docs/architecture.md names files that do not exist: {missing}"


def test_readme_links_the_map():
    assert "(docs/architecture.md)" in (ROOT / "README.md").read_text()
    assert not exists("io/bags/no_such_reader.py")
