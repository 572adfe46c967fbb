"""docs/architecture.md stays true: every file it names exists; README links it and every other
page under docs/, and every local link of README and the docs pages leads to a file."""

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


def local_links(page: Path) -> set[Path]:
    """Files the Markdown links and images of `page` point to (no URLs, no anchors)."""
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text())
    return {(page.parent / t).resolve() for t in targets if "://" not in t}


def test_readme_links_every_docs_page():
    pages = sorted((ROOT / "docs").rglob("*.md"))
    assert DOC in pages and len(pages) > 1
    linked = local_links(ROOT / "README.md")
    missing = [str(p.relative_to(ROOT)) for p in pages if p.resolve() not in linked]
    assert not missing, f"README links no page {missing}"


def test_local_links_lead_to_files():
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        broken = sorted(str(t) for t in local_links(page) if not t.exists())
        assert not broken, f"{page.relative_to(ROOT)} links files that do not exist: {broken}"
